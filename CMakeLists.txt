cmake_minimum_required(VERSION 3.24)
project(silo VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# No -ffast-math: results must be reproducible bit for bit, and FMA contraction is switched off
# so that the same source gives the same rounding on every host compiler. x86-64-v2, not v3:
# with AVX2 and FMA available GCC 12's vectorizer fuses the multiply and alternating add/subtract
# of some vector expressions (vfmsubadd) even with contraction off, which changed the bits of rod
# axes (docs/decisions/cpu-backend-speed.md). The CPU backend's sphere blocks have a second copy
# for AVX2 without FMA, chosen at run time (engine/core/cpu_vectors.hpp).
# In every build type (a Debug build must give the bits a Release build gives;
# tests/engine/test_build_flags.cpp fails without them).
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-march=x86-64-v2> $<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off>)
set(CMAKE_CXX_FLAGS_RELEASE "-O3")

set(SILO_CUDA "AUTO" CACHE STRING "Build the CUDA backend: AUTO (if nvcc is found), ON, OFF")
set_property(CACHE SILO_CUDA PROPERTY STRINGS AUTO ON OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

set(SILO_HAVE_CUDA OFF)
if(NOT SILO_CUDA STREQUAL "OFF")
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    enable_language(CUDA)
    find_package(CUDAToolkit REQUIRED)
    # The step graph's while node needs CUDA 12.4 (docs/decisions/cuda-step-scheme.md).
    if(CUDAToolkit_VERSION VERSION_LESS 12.4)
      if(SILO_CUDA STREQUAL "ON")
        message(FATAL_ERROR "SILO_CUDA=ON: the CUDA backend needs CUDA 12.4 or newer (found ${CUDAToolkit_VERSION})")
      endif()
      message(STATUS "silo: CUDA ${CUDAToolkit_VERSION} is older than 12.4: building without the CUDA backend")
      set(SILO_CUDA_TOO_OLD ON)
    endif()
  endif()
  if(CMAKE_CUDA_COMPILER AND NOT SILO_CUDA_TOO_OLD)
    # Unset, CMake takes nvcc's default (nvcc 13: sm_75 with its PTX, which the driver compiles
    # for any newer GPU at first use; CI builds that). Older CMake's 52 becomes 90. Benchmarks and
    # the device scripts configure -DCMAKE_CUDA_ARCHITECTURES=90 (H100, H200).
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES OR CMAKE_CUDA_ARCHITECTURES STREQUAL "52")
      set(CMAKE_CUDA_ARCHITECTURES 90)
    endif()
    # -lineinfo maps Nsight Compute's stall samples to source lines (it does not change the
    # generated code). No contractions (-fmad=false, like the CPU's -ffp-contract=off): both
    # backends then round the same operations the same way and give the same bits. The CUDA
    # sources are C++17 (engine/CMakeLists.txt).
    set(CMAKE_CUDA_FLAGS "${CMAKE_CUDA_FLAGS} -fmad=false --expt-relaxed-constexpr -lineinfo")
    set(SILO_HAVE_CUDA ON)
  elseif(SILO_CUDA STREQUAL "ON")
    message(FATAL_ERROR "SILO_CUDA=ON but no CUDA compiler was found")
  endif()
endif()
message(STATUS "silo: CUDA backend ${SILO_HAVE_CUDA}")

add_subdirectory(process)
add_subdirectory(engine)
foreach(module validation analysis db campaign reports)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
add_subdirectory(app)
add_subdirectory(bench)
include(bench/gpu.cmake)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
