# The DDS camera source on loopback (domains 87–88): hostile header stamps and a CameraInfo that
# disagrees with the calibration.
pointact_test(dds_camera_test SOURCES dds_camera_test.cpp DEPS pointact::dds_camera pointact::dds)
