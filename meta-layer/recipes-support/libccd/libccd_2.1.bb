SUMMARY = "Collision detection between convex shapes"
DESCRIPTION = "libccd implements GJK, EPA and MPR for collision detection between \
               convex shapes. FCL, which arkiosk checks collisions with, builds on it."
HOMEPAGE = "https://github.com/danfis/libccd"
SECTION = "libs"
LICENSE = "BSD-3-Clause"
LIC_FILES_CHKSUM = "file://BSD-LICENSE;md5=ff7a32175d897961df3eec70a6166429"

SRC_URI = "git://github.com/danfis/libccd.git;protocol=https;branch=master;tag=v${PV}"
SRCREV = "7931e764a19ef6b21b443376c699bbc9c6d4fba8"

inherit cmake

# FCL needs libccd in double precision, as Debian builds it.
EXTRA_OECMAKE = "-DENABLE_DOUBLE_PRECISION=ON \
                 -DBUILD_DOCUMENTATION=OFF \
                 -DBUILD_TESTING=OFF"

CVE_PRODUCT = "libccd"
