SUMMARY = "Mesh optimization library"
DESCRIPTION = "Simplification and other processing of triangle meshes. arkiosk builds \
               the levels of detail of large glTF models with its simplifier."
HOMEPAGE = "https://github.com/zeux/meshoptimizer"
SECTION = "libs"
LICENSE = "MIT"
LIC_FILES_CHKSUM = "file://LICENSE.md;md5=57294078a618bba188464f9aecf3e92f"

# The release Debian 12 packages (0.18), which arkiosk is tested with.
SRC_URI = "git://github.com/zeux/meshoptimizer.git;protocol=https;branch=master;tag=v${PV}"
SRCREV = "e62c41e47cfdaf014c1e2a98dfeb571dd60c271f"

inherit cmake

# A shared library, as Debian's; no demo, no gltfpack.
EXTRA_OECMAKE = "-DMESHOPT_BUILD_SHARED_LIBS=ON \
                 -DMESHOPT_BUILD_DEMO=OFF \
                 -DMESHOPT_BUILD_GLTFPACK=OFF"

CVE_PRODUCT = "meshoptimizer"
