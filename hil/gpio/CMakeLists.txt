# The emulated GPIO chip: /dev/gpiochip0 under umockdev, in the process under test.
arkiosk_module(hil_gpio KIND hil
  SOURCES src/gpio_chip_emulator.cpp
  MODULES core hil_umockdev
  PRIVATE_LIBS PkgConfig::UMOCKDEV)
