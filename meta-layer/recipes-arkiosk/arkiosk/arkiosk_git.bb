SUMMARY = "arkiosk augmented-reality kiosk appliance"
DESCRIPTION = "Live video and registered virtual objects on KMS, with real objects \
               occluding virtual ones, collisions and gravity, a 6D USB HID tracker \
               and field calibration from GPIO buttons (a modern ECRC Grasp)."
SECTION = "graphics"
LICENSE = "MIT"
LIC_FILES_CHKSUM = "file://LICENSE;md5=3cc71345d9b66fc4c49a4ad7c5da8974"

# What every build needs: maths, calibration, rendering, collision, configuration.
DEPENDS = "ceres-solver \
           cli11 \
           fcl \
           fmt \
           libeigen \
           meshoptimizer \
           nlohmann-json \
           opencv \
           spdlog \
           stb \
           tinygltf \
           tinyobjloader \
           tl-expected \
           tomlplusplus \
           virtual/egl \
           virtual/libgles2"

PV = "0.1.0+git"

# The layer lives in the project's own repository: by default bitbake fetches the
# repository this recipe sits in. A release pins SRCREV (docs/deploy.md).
ARKIOSK_GIT_URI ??= "git://${THISDIR}/../../..;protocol=file;branch=main"
SRC_URI = "${ARKIOSK_GIT_URI} \
           file://arkiosk.service"

# The default follows the branch; a release build sets SRCREV to its commit.
# nooelint: oelint.vars.autorev
SRCREV ??= "${AUTOREV}"

inherit cmake pkgconfig systemd useradd

# The device backends, each of which CMake can switch off (ARKIOSK_WITH_*). gpiod is the
# field menu's buttons: the driver speaks libgpiod 1 or 2, whichever the release has.
PACKAGECONFIG ??= "libcamera hidapi kms gpiod"
PACKAGECONFIG[libcamera] = "-DARKIOSK_WITH_LIBCAMERA=ON,-DARKIOSK_WITH_LIBCAMERA=OFF,libcamera"
PACKAGECONFIG[hidapi] = "-DARKIOSK_WITH_HIDAPI=ON,-DARKIOSK_WITH_HIDAPI=OFF,hidapi libusb1"
PACKAGECONFIG[gpiod] = "-DARKIOSK_WITH_GPIOD=ON,-DARKIOSK_WITH_GPIOD=OFF,libgpiod"
PACKAGECONFIG[kms] = "-DARKIOSK_WITH_KMS=ON,-DARKIOSK_WITH_KMS=OFF,libdrm virtual/libgbm"

# The box has no tests, test-only hooks, benchmarks, emulated devices (umockdev) or
# windows (GLFW) (CI builds the same as the preset `box`), and
# does not build the tracker's Cortex-M firmware (that needs arm-none-eabi-gcc); the
# scene and font paths are the target's, not the build host's.
EXTRA_OECMAKE = "-DARKIOSK_BUILD_TESTS=OFF \
                 -DARKIOSK_TEST_HOOKS=OFF \
                 -DARKIOSK_WITH_MCU_FIRMWARE=OFF \
                 -DARKIOSK_BUILD_BENCH=OFF \
                 -DARKIOSK_WITH_UMOCKDEV=OFF \
                 -DARKIOSK_WITH_GLFW=OFF \
                 -DARKIOSK_SCENES_DIR=${datadir}/arkiosk/scenes \
                 -DARKIOSK_FONT=${datadir}/fonts/truetype/DejaVuSans.ttf \
                 -DARKIOSK_BOLD_FONT=${datadir}/fonts/truetype/DejaVuSans-Bold.ttf"

# The service's own user and group; the udev rules give its devices to the group.
USERADD_PACKAGES = "${PN}"
GROUPADD_PARAM:${PN} = "--system arkiosk"
USERADD_PARAM:${PN} = "--system --gid arkiosk --groups video,render \
                       --home-dir ${localstatedir}/lib/arkiosk --no-create-home \
                       --shell /sbin/nologin arkiosk"

SYSTEMD_SERVICE:${PN} = "arkiosk.service"
SYSTEMD_AUTO_ENABLE:${PN} = "enable"

do_install:append() {
    install -d ${D}${systemd_system_unitdir}
    install -m 0644 ${UNPACKDIR}/arkiosk.service ${D}${systemd_system_unitdir}/arkiosk.service
    # The configuration is root's, readable by the service's group only.
    chown root:arkiosk ${D}${sysconfdir}/arkiosk/arkiosk.toml
    chmod 0640 ${D}${sysconfdir}/arkiosk/arkiosk.toml
}

CONFFILES:${PN} = "${sysconfdir}/arkiosk/arkiosk.toml"

RDEPENDS:${PN} = "arkiosk-udev-rules \
                  ttf-dejavu-sans"

CVE_PRODUCT = "arkiosk"
