SUMMARY = "Wavefront OBJ loader"
DESCRIPTION = "A small C++ loader for Wavefront .obj/.mtl files. arkiosk reads its \
               virtual objects and registered real models with it."
HOMEPAGE = "https://github.com/tinyobjloader/tinyobjloader"
SECTION = "libs"
LICENSE = "MIT"
LIC_FILES_CHKSUM = "file://LICENSE;md5=198a1c5dbf47927de8033bfac553cdd0"

# The release Debian 12 packages (2.0.0~rc10), which arkiosk is tested with.
PV = "2.0.0~rc10"
SRC_URI = "git://github.com/tinyobjloader/tinyobjloader.git;protocol=https;branch=release;tag=v2.0.0rc10"
SRCREV = "f48bd0bfb9b00ed1f5b13dbcdbd7909ca8bd49b5"

inherit cmake

# A shared library, as Debian's.
EXTRA_OECMAKE = "-DBUILD_SHARED_LIBS=ON \
                 -DTINYOBJLOADER_BUILD_TEST_LOADER=OFF \
                 -DTINYOBJLOADER_BUILD_OBJ_STICHER=OFF"

FILES:${PN}-dev += "${libdir}/tinyobjloader/cmake"

CVE_PRODUCT = "tinyobjloader"
