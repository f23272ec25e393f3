# GPIO outputs behind hal/include/hal/gpio.hpp: libgpiod 1.6 (Linux) and the recording fake.
avc_add_hal(gpio
  SOURCES linux/gpio_libgpiod.cpp fake/gpio_fake.cpp
  DEPS PkgConfig::GPIOD)
