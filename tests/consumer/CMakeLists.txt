# A C++ application that uses an installed gfxcore, as any user's would.
cmake_minimum_required(VERSION 3.18)
project(gfxcore_consumer LANGUAGES CXX)

find_package(gfxcore 0.1 REQUIRED)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE gfxcore::gfxcore gfxcore::io)
