include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS duet_kinematics duet_collision duet_trajectory duet_engine duet_duet
        EXPORT duetTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION include)
install(EXPORT duetTargets NAMESPACE duet:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/duet)
configure_package_config_file(cmake/duetConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/duetConfig.cmake"
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/duet)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/duetConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/duetConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/duetConfigVersion.cmake"
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/duet)
# The robot data (URDFs, meshes, setups, scenes, queries) is installed beside the library so an installed
# controller can load the shipped setups.
install(DIRECTORY robots/ DESTINATION ${CMAKE_INSTALL_DATADIR}/duet/robots)
