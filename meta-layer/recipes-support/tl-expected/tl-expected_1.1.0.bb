SUMMARY = "C++11/14/17 std::expected with functional-style extensions"
DESCRIPTION = "tl::expected, a header-only implementation of std::expected. arkiosk \
               returns every error through it. The headers are in the -dev \
               package, and the main package is empty."
HOMEPAGE = "https://github.com/TartanLlama/expected"
SECTION = "devel"
LICENSE = "CC0-1.0"
LIC_FILES_CHKSUM = "file://COPYING;md5=65d3616852dbf7b1a6d4b53b00626032"

# 1.1.0, not Debian 12's 1.0.0: 1.0.0's CMake fetches a helper from the network at
# configure time; 1.1.0 fetches only for its tests, which are off. The API arkiosk uses
# is the same.
SRC_URI = "git://github.com/TartanLlama/expected.git;protocol=https;branch=master;tag=v${PV}"
SRCREV = "292eff8bd8ee230a7df1d6a1c00c4ea0eb2f0362"

inherit cmake

EXTRA_OECMAKE = "-DEXPECTED_BUILD_TESTS=OFF \
                 -DEXPECTED_BUILD_PACKAGE=OFF"

ALLOW_EMPTY:${PN} = "1"

CVE_PRODUCT = "expected"
