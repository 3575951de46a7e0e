# The IDL pointact compiles and the ROS 2 .msg files must describe the same wire layout.
find_program(POINTACT_PYTHON3 NAMES python3 REQUIRED)
add_test(NAME msgs_idl_matches_ros_msg
         COMMAND ${POINTACT_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_idl_matches_msg.py
                 ${PROJECT_SOURCE_DIR}/runtime/msgs/idl/pointact_msgs.idl ${PROJECT_SOURCE_DIR}/runtime/msgs/pointact_msgs/msg)
# ... and the checker must notice a difference: a copy with two fields swapped fails.
add_test(NAME msgs_idl_check_detects_mismatch
         COMMAND sh -c "d=$(mktemp -d) && cp ${PROJECT_SOURCE_DIR}/runtime/msgs/pointact_msgs/msg/*.msg $d/ && sed -i 's/^uint16 horizon$/uint16 tmp_swap/; s/^uint16 action_dim$/uint16 horizon/; s/^uint16 tmp_swap$/uint16 action_dim/' $d/ActionChunk.msg && ! ${POINTACT_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_idl_matches_msg.py ${PROJECT_SOURCE_DIR}/runtime/msgs/idl/pointact_msgs.idl $d; rc=$?; rm -rf $d; exit $rc")
pointact_test(msgs_test SOURCES msgs_test.cpp DEPS pointact::msgs)
