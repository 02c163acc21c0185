# The emulated GPIO chip: /dev/gpiochip0 under umockdev, in the process under test; it
# speaks the kernel's v1 and v2 GPIO character-device ABIs (src/gpio_v2_config: v2 configs).
arkiosk_module(hil_gpio KIND hil
  SOURCES src/gpio_chip_emulator.cpp src/gpio_v2_config.cpp
  MODULES core hil_umockdev
  PRIVATE_LIBS PkgConfig::UMOCKDEV)
