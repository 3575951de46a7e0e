# runtime/: everything between the sensors and the DDS wire on the robot computer.
add_subdirectory(config)
add_subdirectory(geometry)
add_subdirectory(msgs)
add_subdirectory(core)
add_subdirectory(dds)
add_subdirectory(sensors)
add_subdirectory(pipeline)
add_subdirectory(node)
