SUMMARY = "glTF 2.0 loader"
DESCRIPTION = "A C++ loader for glTF 2.0 models (.gltf and .glb), decoding their \
               images with the stb_image it bundles. arkiosk reads the virtual \
               objects and registered real models people bring with it."
HOMEPAGE = "https://github.com/syoyo/tinygltf"
SECTION = "libs"
LICENSE = "MIT"
LIC_FILES_CHKSUM = "file://LICENSE;md5=82f6e601fc2fd27cbf55d6f5f176d017"

# The release Debian 12 packages (2.7.0), which arkiosk is tested with.
SRC_URI = "git://github.com/syoyo/tinygltf.git;protocol=https;branch=release;tag=v${PV}"
SRCREV = "584f1dfbe4f11c1e8209e5bf8b44858bafadf812"

inherit cmake

# A shared library, as Debian's; its CMake package names the target tinygltf::tinygltf
# (Debian's renames it TinyGLTF::TinyGLTF; arkiosk's build takes either).
EXTRA_OECMAKE = "-DBUILD_SHARED_LIBS=ON \
                 -DTINYGLTF_BUILD_LOADER_EXAMPLE=OFF \
                 -DTINYGLTF_HEADER_ONLY=OFF \
                 -DTINYGLTF_INSTALL=ON"

CVE_PRODUCT = "tinygltf"
