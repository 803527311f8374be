# the protocol's C++ code, generated from proto/vrl_net.proto by Debian's protoc
set(_vrl_proto ${PROJECT_SOURCE_DIR}/proto/vrl_net.proto)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/vrl_net.pb.cc ${CMAKE_CURRENT_BINARY_DIR}/vrl_net.pb.h
  COMMAND protobuf::protoc --cpp_out=${CMAKE_CURRENT_BINARY_DIR} -I ${PROJECT_SOURCE_DIR}/proto ${_vrl_proto}
  DEPENDS ${_vrl_proto}
  COMMENT "protoc vrl_net.proto")
add_library(vrl_net_proto STATIC ${CMAKE_CURRENT_BINARY_DIR}/vrl_net.pb.cc)
# generated code is not ours to warn about
target_include_directories(vrl_net_proto SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(vrl_net_proto PUBLIC protobuf::libprotobuf)
target_compile_options(vrl_net_proto PRIVATE -w)
set_target_properties(vrl_net_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(vrl_net protocol.cpp transport.cpp event_log.cpp node.cpp replies.cpp setpoint_guard.cpp robot_node.cpp
  sensor_node.cpp device_node.cpp tracker_node.cpp virtual_node.cpp session.cpp remote_hardware.cpp remote_env.cpp realtime.cpp node_thread.cpp)
add_library(vrl::net ALIAS vrl_net)
target_link_libraries(vrl_net PUBLIC vrl::experiment vrl_net_proto cppzmq Threads::Threads PRIVATE fmt::fmt)

vrl_test(net_test UNITY test/protocol_test.cpp test/guard_test.cpp test/nodes_test.cpp test/transport_test.cpp
         test/tracker_test.cpp test/trust_test.cpp test/remote_hardware_test.cpp
         LIBS vrl::net)

# libFuzzer target on message decoding (clang only): cmake -DVRL_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++
if(VRL_FUZZ)
  # the decoder is compiled into the target itself, so that libFuzzer sees its coverage
  add_executable(net_fuzz ${PROJECT_SOURCE_DIR}/fuzz/decode_fuzz.cpp protocol.cpp)
  target_compile_options(net_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(net_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  target_include_directories(net_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(net_fuzz PRIVATE vrl_net_proto fmt::fmt)
  set_target_properties(net_fuzz PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()

# runs across real processes over loopback (src/vrl/net/test/process_test.py); Debian's python3
if(VRL_BUILD_TESTS)
  set(_vrl_pt ${CMAKE_CURRENT_SOURCE_DIR}/test/process_test.py)
  foreach(_case equal real kill tracker stall curve bridge trackerbridge sigint view orphans stallrt upstop upstopterm upwidth stale streamstop refused)
    add_test(NAME net.process.${_case} COMMAND /usr/bin/python3 ${_vrl_pt} ${_case} $<TARGET_FILE:vrl>)
    set_tests_properties(net.process.${_case} PROPERTIES TIMEOUT 180
      ENVIRONMENT "VRL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
