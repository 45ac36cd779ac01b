# marc::bridge — `marc bridge`: a domain's topics live over the Foxglove WebSocket protocol
# (docs/live-view.md). marc_foxglove_ws is the protocol server on websocketpp (Debian's
# libwebsocketpp-dev, header-only) with standalone asio (libasio-dev); it is compiled as C++17
# because websocketpp 0.8.2's headers do not compile as C++20 (template-ids on constructors),
# and nothing of websocketpp is in its header. marc_bridge feeds it from the bus (a Recorder
# without a file).
find_package(nlohmann_json REQUIRED)
find_package(websocketpp REQUIRED)
find_package(Threads REQUIRED)
add_library(marc_foxglove_ws src/foxglove_server.cpp)
add_library(marc::foxglove_ws ALIAS marc_foxglove_ws)
set_target_properties(marc_foxglove_ws PROPERTIES CXX_STANDARD 17)
target_include_directories(marc_foxglove_ws PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(marc_foxglove_ws PUBLIC Threads::Threads PRIVATE websocketpp::websocketpp nlohmann_json::nlohmann_json marc::warnings)

add_library(marc_bridge src/bridge.cpp src/well_known.cpp)
add_library(marc::bridge ALIAS marc_bridge)
target_include_directories(marc_bridge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(marc_bridge PUBLIC marc::foxglove_ws marc::bus marc::record_live PRIVATE nlohmann_json::nlohmann_json marc::warnings)
target_compile_features(marc_bridge PUBLIC cxx_std_20)
