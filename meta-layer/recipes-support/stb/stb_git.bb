SUMMARY = "Single-file public domain libraries for C/C++"
DESCRIPTION = "Sean Barrett's single-header libraries. arkiosk uses stb_truetype \
               for its on-screen text and compiles its implementation itself, so \
               the headers are all it needs: they are in the -dev package, and \
               the main package is empty."
HOMEPAGE = "https://github.com/nothings/stb"
SECTION = "devel"
LICENSE = "MIT | Unlicense"
LIC_FILES_CHKSUM = "file://LICENSE;md5=fb994481c55623ef338885280e676f3b"

# The revision Debian 12 packages (0.0~git20220908.8b5f1f3), which arkiosk is tested with.
PV = "0.0+git"
SRC_URI = "git://github.com/nothings/stb.git;protocol=https;branch=master \
           file://stb.pc.in"
SRCREV = "8b5f1f37b5b75829fc72d38e7b5d4bcbf8a26d55"

do_configure[noexec] = "1"
do_compile[noexec] = "1"

# The headers under include/stb, and a pkg-config file without a library (Debian's
# stb.pc also points at include/stb; pkg-config puts the sysroot in front of the path).
do_install() {
    install -d ${D}${includedir}/stb ${D}${libdir}/pkgconfig
    install -m 0644 ${S}/*.h ${D}${includedir}/stb/
    sed -e 's|@INCLUDEDIR@|${includedir}/stb|' ${UNPACKDIR}/stb.pc.in > ${D}${libdir}/pkgconfig/stb.pc
}

ALLOW_EMPTY:${PN} = "1"

CVE_PRODUCT = "stb"
