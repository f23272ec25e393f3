# Serial link: the SerialPort backends (termios, libserialport), recording files and replay,
# and the LMS200 driver. Interfaces in include/hal/; docs/serial.md.

# .avcrec writer/reader and the replay SerialPort (no OS serial code).
avc_add_hal(recording
  SOURCES replay/recording_file.cpp replay/replay_serial_port.cpp replay/recording_decode.cpp
  DEPS avc::rec avc::lms200)

# termios + libserialport backends and the spec-string factory (which also makes replay ports).
avc_add_hal(serial
  SOURCES linux/serial_termios.cpp linux/serial_termios2.cpp linux/serial_libserialport.cpp linux/serial_factory.cpp
  DEPS avc::hal_recording PkgConfig::SERIALPORT)

# The LMS200 driver state machine over any SerialPort.
avc_add_hal(lms200
  SOURCES lms200/lms200_driver.cpp lms200/lms200_driver_io.cpp
  DEPS avc::lms200)

# Session directories (serial.avcrec, frames.avcf, scene.json, truth.json): the one loader that
# avcd and the host tools share, with its small JSON reader (no nlohmann-json: avcd links it).
avc_add_hal(session
  SOURCES replay/json_lite.cpp replay/session.cpp
  DEPS avc::hal_recording avc::cloud)
