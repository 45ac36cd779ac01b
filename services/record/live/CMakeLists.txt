# marc::record_live — the transport part of recording (docs/recording.md): Recorder (a domain's
# topics into MCAP files) and Player (a recording republished), over the bus with the IDL types.
# `marc record` and `marc play` parse options and print what these return; the MCAP format
# itself is marc::record (no DDS).
find_package(nlohmann_json REQUIRED)
add_library(marc_record_live src/recorder.cpp src/player.cpp)
add_library(marc::record_live ALIAS marc_record_live)
target_include_directories(marc_record_live PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(marc_record_live PUBLIC marc::record marc::bus PRIVATE nlohmann_json::nlohmann_json marc::warnings)
target_compile_features(marc_record_live PUBLIC cxx_std_20)
