# End-to-end: mien-device on a real face over real UDP on loopback into mien-host.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME e2e.astronaut_udp
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_chain_udp.py
    --device $<TARGET_FILE:mien-device> --host $<TARGET_FILE:mien-host>
    --make-sequence $<TARGET_FILE:mien-make-sequence>
    --image ${PROJECT_SOURCE_DIR}/config/samples/astronaut.png
    --work ${CMAKE_CURRENT_BINARY_DIR}/astronaut_udp)
set_tests_properties(e2e.astronaut_udp PROPERTIES LABELS "e2e" TIMEOUT 300 SKIP_RETURN_CODE 77)

add_test(NAME e2e.cli_errors
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_errors.py
    --device $<TARGET_FILE:mien-device> --host $<TARGET_FILE:mien-host>
    --image ${PROJECT_SOURCE_DIR}/config/samples/astronaut.png
    --work ${CMAKE_CURRENT_BINARY_DIR}/cli_errors)
set_tests_properties(e2e.cli_errors PROPERTIES LABELS "e2e" TIMEOUT 120)

add_test(NAME e2e.astronaut_serial
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_chain_serial.py
    --device $<TARGET_FILE:mien-device> --host $<TARGET_FILE:mien-host>
    --image ${PROJECT_SOURCE_DIR}/config/samples/astronaut.png
    --work ${CMAKE_CURRENT_BINARY_DIR}/astronaut_serial)
set_tests_properties(e2e.astronaut_serial PROPERTIES LABELS "e2e" TIMEOUT 300)

add_test(NAME e2e.auth
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_auth.py
    --device $<TARGET_FILE:mien-device> --host $<TARGET_FILE:mien-host>
    --image ${PROJECT_SOURCE_DIR}/config/samples/astronaut.png
    --work ${CMAKE_CURRENT_BINARY_DIR}/auth)
set_tests_properties(e2e.auth PROPERTIES LABELS "e2e" TIMEOUT 180)

add_test(NAME e2e.device_resilience
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_device_resilience.py
    --device $<TARGET_FILE:mien-device> --make-sequence $<TARGET_FILE:mien-make-sequence>
    --image ${PROJECT_SOURCE_DIR}/config/samples/astronaut.png
    --work ${CMAKE_CURRENT_BINARY_DIR}/device_resilience)
set_tests_properties(e2e.device_resilience PROPERTIES LABELS "e2e" TIMEOUT 180)

# Paper §7.2: state-aware fitting must not lose to direct fitting on
# wrong-expression frames, and must beat it with wrong mouth-corner or eyelid
# landmarks (tools/fit_eval).
add_test(NAME eval.fit_state_aware_vs_direct
  COMMAND mien-fit-eval --check --out ${CMAKE_CURRENT_BINARY_DIR}/fit_eval)
set_tests_properties(eval.fit_state_aware_vs_direct PROPERTIES LABELS "eval" TIMEOUT 120)

# Game engines and VTuber tools (docs/forwarding.md): VMC checked with
# python-osc (from PyPI into a venv under the build tree; skipped offline),
# OpenSeeFace packets, replay, several devices, and the Python client's own tests.
add_test(NAME e2e.vmc_forward
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_vmc_forward.py
    --host $<TARGET_FILE:mien-host> --venv ${PROJECT_BINARY_DIR}/py-venv)
set_tests_properties(e2e.vmc_forward PROPERTIES LABELS "e2e" TIMEOUT 180 SKIP_RETURN_CODE 77)
add_test(NAME e2e.osf_packet
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_osf_packet.py
    --host $<TARGET_FILE:mien-host> --work ${CMAKE_CURRENT_BINARY_DIR}/osf_packet)
set_tests_properties(e2e.osf_packet PROPERTIES LABELS "e2e" TIMEOUT 60)
# The OpenSeeFace and VMC outputs read as their receivers read them, motion by
# motion, against the real OpenSeeFace tracker's packets on the same frames
# (the capture in tests/data/osf/). The live run of facetracker.py is opt-in:
#   MIEN_OPENSEEFACE=DIR MIEN_OPENSEEFACE_PYTHON=PY ctest --test-dir build/release -L reference
foreach(run IN ITEMS capture live)
  if(run STREQUAL "capture")
    set(name e2e.osf_reference)
    set(label e2e)
    set(extra "")
  else()
    set(name reference.osf_tracker_live)
    set(label reference)
    set(extra --require-tracker)
  endif()
  add_test(NAME ${name}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_osf_reference.py
      --device $<TARGET_FILE:mien-device> --host $<TARGET_FILE:mien-host>
      --synth-clip $<TARGET_FILE:mien-synth-clip> --work ${CMAKE_CURRENT_BINARY_DIR}/${name} ${extra})
  set_tests_properties(${name} PROPERTIES LABELS "${label}" TIMEOUT 300 SKIP_RETURN_CODE 77)
endforeach()
add_test(NAME e2e.replay_timing
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_replay_timing.py
    --host $<TARGET_FILE:mien-host> --work ${CMAKE_CURRENT_BINARY_DIR}/replay_timing)
set_tests_properties(e2e.replay_timing PROPERTIES LABELS "e2e" TIMEOUT 120)
add_test(NAME e2e.multi_device
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_multi_device.py
    --host $<TARGET_FILE:mien-host>)
set_tests_properties(e2e.multi_device PROPERTIES LABELS "e2e" TIMEOUT 60)
add_test(NAME python_client.unit
  COMMAND ${Python3_EXECUTABLE} -m unittest discover -s ${PROJECT_SOURCE_DIR}/clients/python/tests)
set_tests_properties(python_client.unit PROPERTIES LABELS "python" TIMEOUT 60)

# The emulated camera: every bundled script through mien-device over UDP into
# mien-host, checked against its ground truth; the direct-fit reference is the
# baseline the tolerances are measured on (docs/emulated-camera.md).
add_test(NAME e2e.synth_udp
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_synth_udp.py
    --device $<TARGET_FILE:mien-device> --host $<TARGET_FILE:mien-host>
    --synth-clip $<TARGET_FILE:mien-synth-clip> --scripts ${PROJECT_SOURCE_DIR}/config/scripts
    --fit reference --work ${CMAKE_CURRENT_BINARY_DIR}/synth_udp)
set_tests_properties(e2e.synth_udp PROPERTIES LABELS "e2e" TIMEOUT 900)

# Soak (tests/e2e/test_soak.py): device -> host over UDP through a relay that
# drops 1 % and reorders 1 %; memory and descriptors must stay flat. 20 s in
# the default suite; the 10-minute run is opt-in:
#   ctest --test-dir build/release -L soak
foreach(run IN ITEMS short long)
  if(run STREQUAL "short")
    set(seconds 20)
    set(label e2e)
    set(name e2e.soak_short)
  else()
    set(seconds 600)
    set(label soak)
    set(name soak.udp_10min)
  endif()
  add_test(NAME ${name}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_soak.py
      --device $<TARGET_FILE:mien-device> --host $<TARGET_FILE:mien-host>
      --image ${PROJECT_SOURCE_DIR}/config/samples/astronaut.png --seconds ${seconds}
      --work ${CMAKE_CURRENT_BINARY_DIR}/${name})
  math(EXPR limit "${seconds} * 2 + 120")
  set_tests_properties(${name} PROPERTIES LABELS "${label}" TIMEOUT ${limit})
endforeach()

add_test(NAME e2e.install_prefix
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_install_prefix.py
    --build ${PROJECT_BINARY_DIR} --source ${PROJECT_SOURCE_DIR}
    --work ${CMAKE_CURRENT_BINARY_DIR}/install_prefix)
set_tests_properties(e2e.install_prefix PROPERTIES LABELS "e2e" TIMEOUT 300)

add_test(NAME e2e.kiosk
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_kiosk.py
    --kiosk ${PROJECT_SOURCE_DIR}/packaging/mien-kiosk --work ${CMAKE_CURRENT_BINARY_DIR}/kiosk)
set_tests_properties(e2e.kiosk PROPERTIES LABELS "e2e" TIMEOUT 60)
