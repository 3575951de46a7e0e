# runtime/: everything between the sensors and the DDS wire on the robot computer.
add_subdirectory(config)
add_subdirectory(geometry)
