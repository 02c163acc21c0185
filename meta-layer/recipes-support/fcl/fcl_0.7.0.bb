SUMMARY = "Flexible Collision Library"
DESCRIPTION = "FCL checks collisions and distances between geometric models \
               (meshes, boxes, convex shapes). arkiosk uses it to stop virtual \
               objects at registered real ones."
HOMEPAGE = "https://github.com/flexible-collision-library/fcl"
SECTION = "libs"
LICENSE = "BSD-3-Clause"
LIC_FILES_CHKSUM = "file://LICENSE;md5=7de20b14c33be61ee0c714b41e286d0b"

DEPENDS = "libccd libeigen"

SRC_URI = "git://github.com/flexible-collision-library/fcl.git;protocol=https;branch=master;tag=${PV}"
SRCREV = "df2702ca5e703dec98ebd725782ce13862e87fc8"

inherit cmake pkgconfig

# No OctoMap (arkiosk does not use it) and no tests. FCL decides on SSE from the build
# host, which says nothing about the target: it is switched off, and the target's own
# flags (TUNE_CCARGS) apply.
EXTRA_OECMAKE = "-DFCL_WITH_OCTOMAP=OFF \
                 -DFCL_BUILD_TESTS=OFF \
                 -DBUILD_TESTING=OFF \
                 -DFCL_USE_X64_SSE=OFF \
                 -DFCL_USE_HOST_NATIVE_ARCH=OFF"

CVE_PRODUCT = "fcl"
