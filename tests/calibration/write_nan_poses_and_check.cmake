# Writes a pose file whose first sample has a NaN, then runs CMD through run_and_check.cmake.
file(WRITE "${POSES}" "image,x_m,y_m,z_m,qx,qy,qz,qw\npose_000.png,nan,0,0.3,0,0,0,1\n")
include(${CMAKE_CURRENT_LIST_DIR}/../firmware/run_and_check.cmake)
