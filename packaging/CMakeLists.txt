# Install rules and Debian packages (docs/packaging.md).
#
# `cmake --install BUILD [--prefix P]` lays out, under the prefix:
#   bin/                     mien-device, mien-host, mien-synth-clip, mien-kiosk
#   share/mien/              the data the programs look up at run time
#                            (drivers/config/data_dir.h: PREFIX/share/mien)
#   share/doc/mien-*/        copyright, changelog, the user docs
# and, where the FHS wants them for a /usr install (the packages), else
# under the prefix (etc/mien, lib/systemd/system: systemd reads
# /usr/local/lib/systemd/system too):
#   /etc/mien/               device.toml, host.toml (conffiles)
#   /lib/systemd/system/     mien-device.service, mien-host.service
# The programs find their data from where they are (PREFIX/bin ->
# PREFIX/share/mien), so an installed tree can be moved; the units name the
# paths of the prefix configured.
#
# `cpack` (from BUILD/CPackConfig.cmake) makes three packages of the same
# files: mien-device (the board: the program, its config and unit), mien-host
# (the host: the receiver and renderer, the emulated camera, the kiosk
# command) and mien-data (architecture all: models, Candide-3, avatars,
# scripts), with Depends from dpkg-shlibdeps.
include(GNUInstallDirs)

set(MIEN_BINDIR ${CMAKE_INSTALL_FULL_BINDIR})
set(MIEN_SYSCONFDIR ${CMAKE_INSTALL_FULL_SYSCONFDIR})  # /etc for the /usr prefix
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(MIEN_ETC_DEST /etc/mien)
  set(MIEN_UNIT_DEST /lib/systemd/system)
else()
  set(MIEN_ETC_DEST ${CMAKE_INSTALL_SYSCONFDIR}/mien)
  set(MIEN_UNIT_DEST lib/systemd/system)
endif()
set(MIEN_DATA_DEST ${CMAKE_INSTALL_DATADIR}/mien)
set(MIEN_DOCDIR ${CMAKE_INSTALL_FULL_DATADIR}/doc/mien-data)
set(config ${PROJECT_SOURCE_DIR}/config)
set(generated ${CMAKE_CURRENT_BINARY_DIR})

# ---- programs ---------------------------------------------------------------
install(TARGETS mien-device RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT device)
install(TARGETS mien-host mien-synth-clip RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT host)
install(PROGRAMS mien-kiosk DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT host)

# ---- manual pages: each program's --help, at build time --------------------
set(see "The documents in ${CMAKE_INSTALL_FULL_DATADIR}/doc/mien-data (board.md, packaging.md, avatars.md, forwarding.md).")
set(man_pages)
# mien_man_page(NAME COMPONENT SUMMARY PROGRAM [TARGET]): NAME.1.gz from
# PROGRAM --help (run under the cross build's emulator when TARGET is ours).
function(mien_man_page name comp summary program)
  set(target ${ARGN})
  set(emulator "")
  if(target AND CMAKE_CROSSCOMPILING_EMULATOR)
    set(emulator "${CMAKE_CROSSCOMPILING_EMULATOR}")
  endif()
  set(out ${generated}/${name}.1.gz)
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} "-DPROGRAM=${program}" "-DEMULATOR=${emulator}" -DNAME=${name}
      "-DSUMMARY=${summary}" "-DSEE=${see}" -DOUT=${out} -P ${CMAKE_CURRENT_SOURCE_DIR}/manpage.cmake
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/manpage.cmake ${program} ${target}
    COMMENT "Manual page ${name}(1)" VERBATIM)
  install(FILES ${out} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT ${comp})
  set(man_pages ${man_pages} ${out} PARENT_SCOPE)
endfunction()
mien_man_page(mien-device device "camera to avatar face coefficients, on the board"
  $<TARGET_FILE:mien-device> mien-device)
mien_man_page(mien-host host "receive mien's face stream, draw the avatar, forward it"
  $<TARGET_FILE:mien-host> mien-host)
mien_man_page(mien-synth-clip host "the emulated camera's frames and ground truth"
  $<TARGET_FILE:mien-synth-clip> mien-synth-clip)
mien_man_page(mien-kiosk host "set a board up as a mien kiosk" ${CMAKE_CURRENT_SOURCE_DIR}/mien-kiosk)
add_custom_target(mien_man_pages ALL DEPENDS ${man_pages})

# ---- settings and units -----------------------------------------------------
install(FILES ${config}/mien-device.toml DESTINATION ${MIEN_ETC_DEST} RENAME device.toml
  COMPONENT device)
install(FILES ${config}/mien-host.toml DESTINATION ${MIEN_ETC_DEST} RENAME host.toml
  COMPONENT host)
foreach(unit device host)
  configure_file(systemd/mien-${unit}.service.in ${generated}/mien-${unit}.service @ONLY)
  install(FILES ${generated}/mien-${unit}.service DESTINATION ${MIEN_UNIT_DEST} COMPONENT ${unit})
endforeach()

# ---- data -------------------------------------------------------------------
install(FILES ${config}/candide3.wfm ${config}/candide3_aus.txt ${config}/candide3_landmarks.txt
  DESTINATION ${MIEN_DATA_DEST} COMPONENT data)
install(FILES ${config}/states/state_model.bin DESTINATION ${MIEN_DATA_DEST}/states COMPONENT data)
install(FILES ${config}/rig/arkit.txt DESTINATION ${MIEN_DATA_DEST}/rig COMPONENT data)
install(DIRECTORY ${config}/avatars/ DESTINATION ${MIEN_DATA_DEST}/avatars COMPONENT data
  FILES_MATCHING PATTERN "*.glb" PATTERN "*.vrm")
install(DIRECTORY ${config}/scripts/ DESTINATION ${MIEN_DATA_DEST}/scripts COMPONENT data
  FILES_MATCHING PATTERN "*.toml")
install(FILES ${config}/samples/astronaut.png DESTINATION ${MIEN_DATA_DEST}/samples COMPONENT data)
install(FILES ${MIEN_LANDMARK_MODEL_FILE} DESTINATION ${MIEN_DATA_DEST}/models COMPONENT data)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/CREDITS.md
  ${PROJECT_SOURCE_DIR}/docs/board.md ${PROJECT_SOURCE_DIR}/docs/avatars.md
  ${PROJECT_SOURCE_DIR}/docs/forwarding.md ${PROJECT_SOURCE_DIR}/docs/wire-protocol.md
  ${PROJECT_SOURCE_DIR}/docs/state-model.md ${PROJECT_SOURCE_DIR}/docs/emulated-camera.md
  DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/mien-data COMPONENT data)

# ---- Debian: copyright, changelog, maintainer scripts -----------------------
configure_file(debian/changelog.in ${generated}/changelog @ONLY)
execute_process(COMMAND gzip -9nc ${generated}/changelog OUTPUT_FILE ${generated}/changelog.gz
  COMMAND_ERROR_IS_FATAL ANY)
foreach(comp device host data)
  install(FILES debian/copyright ${generated}/changelog.gz
    DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/mien-${comp} COMPONENT ${comp})
endforeach()
foreach(comp device host)
  set(MIEN_PACKAGE mien-${comp})
  set(MIEN_UNIT mien-${comp}.service)
  file(MAKE_DIRECTORY ${generated}/${comp})
  foreach(script postinst prerm postrm)
    configure_file(debian/${script}.in ${generated}/${comp}/${script} @ONLY
      FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
  endforeach()
  file(WRITE ${generated}/${comp}/conffiles "${MIEN_SYSCONFDIR}/mien/${comp}.toml\n")
endforeach()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME mien)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "mien developers <maintainers@users.noreply.mien.example>")
set(CPACK_PACKAGE_DIRECTORY ${PROJECT_BINARY_DIR}/packages)
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_STRIP_FILES ON)
set(CPACK_DEB_COMPONENT_INSTALL ON)
# A cross build (tools/arm/build-packages.sh) packs the programs; mien-data,
# architecture all, comes from the build machine's own build.
if(CMAKE_CROSSCOMPILING)
  set(CPACK_COMPONENTS_ALL device host)
else()
  set(CPACK_COMPONENTS_ALL device host data)
endif()
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION video)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://example.org/mien")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
# Depends of the programs from dpkg-shlibdeps; a cross build has no dpkg
# database of the target, so tools/arm/deb_depends.py reads the target
# packages' shlibs files and passes MIEN_DEB_LIB_DEPENDS_DEVICE / _HOST.
set(MIEN_DEB_LIB_DEPENDS_DEVICE "" CACHE STRING "cross builds: mien-device's library Depends")
set(MIEN_DEB_LIB_DEPENDS_HOST "" CACHE STRING "cross builds: mien-host's library Depends")
set(MIEN_DEB_ARCHITECTURE "" CACHE STRING "the Debian architecture of a cross build's packages")
if(CMAKE_CROSSCOMPILING)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS OFF)
  set(lib_deps_device ", ${MIEN_DEB_LIB_DEPENDS_DEVICE}")
  set(lib_deps_host ", ${MIEN_DEB_LIB_DEPENDS_HOST}")
else()
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
  set(lib_deps_device "")
  set(lib_deps_host "")
endif()
if(MIEN_DEB_ARCHITECTURE)
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${MIEN_DEB_ARCHITECTURE})
endif()
set(data_dep "mien-data (= ${PROJECT_VERSION})")

set(CPACK_DEBIAN_DEVICE_PACKAGE_NAME mien-device)
set(CPACK_DEBIAN_DEVICE_PACKAGE_DEPENDS "${data_dep}, adduser, opencv-data${lib_deps_device}")
set(CPACK_DEBIAN_DEVICE_PACKAGE_SUGGESTS "mien-host")
set(CPACK_DEBIAN_DEVICE_DESCRIPTION "camera to avatar face coefficients, on the board
mien-device reads a camera (V4L2, libcamera, a video file or the emulated
camera of mien-host), tracks 68 face landmarks, recognises face states and
fits the Candide-3 face model in fixed point, and streams 11 action-unit
coefficients and the head pose over UDP or serial; GPIO LEDs show the
states. It links no GL library.")
set(CPACK_DEBIAN_DEVICE_PACKAGE_CONTROL_EXTRA
  ${generated}/device/postinst ${generated}/device/prerm ${generated}/device/postrm
  ${generated}/device/conffiles)

set(CPACK_DEBIAN_HOST_PACKAGE_NAME mien-host)
set(CPACK_DEBIAN_HOST_PACKAGE_DEPENDS "${data_dep}, adduser${lib_deps_host}")
set(CPACK_DEBIAN_HOST_PACKAGE_RECOMMENDS "mien-device")
set(CPACK_DEBIAN_HOST_DESCRIPTION "receive mien's face stream, draw the avatar, forward it
mien-host receives the stream of mien-device, records it, draws a
blendshape or VRM avatar from it (offscreen with OSMesa or in a window)
and forwards it to game engines and VTuber tools (VMC, OpenSeeFace, CSV).
Also here: mien-synth-clip, the emulated camera that mien-device's
synth: source runs, and mien-kiosk, which sets a board up as a kiosk.")
set(CPACK_DEBIAN_HOST_PACKAGE_CONTROL_EXTRA
  ${generated}/host/postinst ${generated}/host/prerm ${generated}/host/postrm ${generated}/host/conffiles)

set(CPACK_DEBIAN_DATA_PACKAGE_NAME mien-data)
set(CPACK_DEBIAN_DATA_PACKAGE_ARCHITECTURE all)
set(CPACK_DEBIAN_DATA_PACKAGE_SHLIBDEPS OFF)
set(CPACK_DEBIAN_DATA_DESCRIPTION "data of the mien face tracker and renderer
The models mien-device and mien-host read: the converted 68-point
landmark model, the face-state classifiers, the Candide-3 face model and
its action units, the bundled avatars (a VRM character among them), the
emulated camera's scripts and a sample photo.")

include(CPack)
