# `cmake --install build [--prefix DIR]`: the libraries, headers and CLI, and a package
# config so that another project can `find_package(alcal)` and link alcal::calib (or any
# other area target).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

get_property(alcal_libraries GLOBAL PROPERTY ALCAL_LIBRARY_TARGETS)
install(TARGETS ${alcal_libraries} EXPORT alcalTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/alcal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/include/alcal/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/alcal)
if(TARGET alcal)
  install(TARGETS alcal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

set(ALCAL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/alcal)
install(EXPORT alcalTargets NAMESPACE alcal:: DESTINATION ${ALCAL_CMAKE_DIR})
configure_package_config_file(cmake/alcalConfig.cmake.in ${PROJECT_BINARY_DIR}/alcalConfig.cmake
                              INSTALL_DESTINATION ${ALCAL_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/alcalConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/alcalConfig.cmake ${PROJECT_BINARY_DIR}/alcalConfigVersion.cmake
        DESTINATION ${ALCAL_CMAKE_DIR})
