include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS duet_kinematics duet_collision duet_trajectory duet_engine duet_duet
        EXPORT duetTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION include)
install(EXPORT duetTargets NAMESPACE duet:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/duet)
# The robots directory goes through PATH_VARS so that duetConfig.cmake computes it from the package's own
# location (the prefix given at install time, relocatable), not from a bare relative path.
set(DUET_INSTALL_ROBOTS_DIR "${CMAKE_INSTALL_DATADIR}/duet/robots")
configure_package_config_file(cmake/duetConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/duetConfig.cmake"
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/duet
                              PATH_VARS DUET_INSTALL_ROBOTS_DIR)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/duetConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/duetConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/duetConfigVersion.cmake"
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/duet)
# The robot data (URDFs, meshes, setups, scenes, queries) is installed beside the library so an installed
# controller can load the shipped setups.
install(DIRECTORY robots/ DESTINATION ${DUET_INSTALL_ROBOTS_DIR})
