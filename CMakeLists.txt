# armangle's native core: one extension module, armangle._core (C++17, nanobind), holding the
# compiled kernels (cpp/*.cpp) and the CasADi objectives generated as C (cpp/generated/*.c,
# written by `python -m armangle.space._codegen`). Built by scikit-build-core when the package is
# installed; nothing is compiled at run time.
cmake_minimum_required(VERSION 3.18...3.31)
project(armangle_core LANGUAGES NONE)

include(CheckLanguage)
check_language(CXX)
check_language(C)
if(NOT CMAKE_CXX_COMPILER OR NOT CMAKE_C_COMPILER)
  message(FATAL_ERROR
    "armangle: no C/C++ compiler found; its native core needs a C++17 compiler "
    "(g++ >= 8 or clang++ >= 7; Debian: apt-get install g++) to be built at install.")
endif()
enable_language(C)
enable_language(CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)
# numpy's C API headers: the one-pose IK/FK entries (cpp/bind_ik.cpp) read their array
# arguments and make their outputs through it, a fraction of a generic array conversion.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import numpy; print(numpy.get_include())"
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE NUMPY_INCLUDE_DIR RESULT_VARIABLE numpy_found)
if(NOT numpy_found EQUAL 0)
  message(FATAL_ERROR "armangle: numpy is needed to build the native core (its C API headers).")
endif()

file(GLOB CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cpp/*.cpp")
file(GLOB GENERATED_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cpp/generated/*.c")

# The generated objectives: large straight-line C; -O2 (-O3 gains nothing on them), and no
# contraction into fused multiply-adds, so that they round as CasADi's own evaluation does.
add_library(armangle_objectives OBJECT ${GENERATED_SOURCES})
set_target_properties(armangle_objectives PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(armangle_objectives PRIVATE -O2 -ffp-contract=off)

nanobind_add_module(_core NB_STATIC ${CORE_SOURCES} $<TARGET_OBJECTS:armangle_objectives>)
target_include_directories(_core PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/cpp")
target_include_directories(_core SYSTEM PRIVATE "${NUMPY_INCLUDE_DIR}")
# -O3 (more inlining of the strided views' index arithmetic: a quarter fewer instructions per
# pose of the IK, 22% fewer for the packed feasible sets, the arm plane 3.9 -> 3.3 us), with
# IEEE arithmetic exactly as written (no fused multiply-adds, no reassociation): the kernels
# are held bit for bit to the results of the code they replaced.
target_compile_options(_core PRIVATE -O3 -ffp-contract=off -fno-fast-math -Wall)
find_package(Threads REQUIRED)
target_link_libraries(_core PRIVATE Threads::Threads)

install(TARGETS _core LIBRARY DESTINATION armangle)
