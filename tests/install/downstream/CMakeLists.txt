# A project outside grainpile that uses an installed grainpile:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<grainpile prefix> && cmake --build build
cmake_minimum_required(VERSION 3.25)
project(grainpile_downstream LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(grainpile 0.1 REQUIRED)

add_executable(downstream main.cpp)
target_link_libraries(downstream PRIVATE grainpile::grainpile)
