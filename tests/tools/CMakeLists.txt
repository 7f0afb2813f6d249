# The face-state training tools' label and warp conventions (tools/states),
# with Debian's python3-numpy, python3-scipy and python3-pil: run by Debian's
# own interpreter, where apt installs them (a python3 earlier in PATH, e.g.
# pyenv's, would not see them).
find_program(MIEN_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT MIEN_DEBIAN_PYTHON3)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  set(MIEN_DEBIAN_PYTHON3 ${Python3_EXECUTABLE})
endif()
add_test(NAME tools.states_conventions
  COMMAND ${MIEN_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_states_tools.py)
set_tests_properties(tools.states_conventions PROPERTIES LABELS "tools" TIMEOUT 120 SKIP_RETURN_CODE 77)
