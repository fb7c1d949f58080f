cmake_minimum_required(VERSION 3.25)
project(millsim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(MILLSIM_WERROR "Treat warnings as errors" OFF)
option(MILLSIM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MILLSIM_NATIVE "Optimise for the CPU of the machine that builds (-march=native)" ON)

find_package(OpenMP REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
# Highway (Debian libhwy-dev): the DEM's contact loops, one contact per vector lane, for the
# instruction set the DEM is compiled for (static dispatch).
find_package(hwy REQUIRED)
# HYPRE (Debian libhypre-dev, built on Open MPI) has no CMake config file.
find_package(MPI REQUIRED COMPONENTS C)
find_path(HYPRE_INCLUDE_DIR HYPRE_struct_ls.h PATH_SUFFIXES hypre REQUIRED)
find_library(HYPRE_LIBRARY HYPRE REQUIRED)

add_compile_options(-Wall -Wextra -Wpedantic)
if(MILLSIM_WERROR)
  add_compile_options(-Werror)
endif()
if(MILLSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
# The DEM's instruction set is chosen when the build is configured, for the host (AVX-512 or
# AVX2 and FMA on this project's machines); -DMILLSIM_NATIVE=OFF gives the portable baseline
# of the target (x86-64 or aarch64), which builds and passes the same tests. The DEM uses FMA;
# the fluid and the averagers are built for the host too but without contracted products
# (-ffp-contract=off), so their roundings stay those of the baseline build, on which the
# fluid's round-off tests (k-epsilon's wall stress in solid-body rotation, 1e-12) were set.
# -DMILLSIM_NO_AVX512=ON keeps the host's instructions but AVX-512, which valgrind 3.19 cannot
# run: the build that callgrind counts (docs/performance.md).
option(MILLSIM_NO_AVX512 "With MILLSIM_NATIVE, leave out AVX-512 (for valgrind)" OFF)
include(CheckCXXCompilerFlag)
set(MILLSIM_ARCH_FLAGS "")
if(MILLSIM_NATIVE)
  check_cxx_compiler_flag(-march=native MILLSIM_HAS_MARCH_NATIVE)
  if(MILLSIM_HAS_MARCH_NATIVE)
    set(MILLSIM_ARCH_FLAGS -march=native)
    if(MILLSIM_NO_AVX512)
      # AVX2 with its gathers (GCC's AMD tuning would emulate them with scalar loads), so
      # that the counted instructions follow the AVX-512 build's loops.
      list(APPEND MILLSIM_ARCH_FLAGS -mno-avx512f -mtune-ctrl=use_gather_4parts,use_gather_2parts)
    endif()
  endif()
endif()
# No errno from sqrt and friends: lets the contact loops use the vector square root.
add_compile_options(-fno-math-errno)
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

# Modules depend one way: core <- geometry <- dem, cfd <- analysis, io <- app.
add_library(millsim_core src/core/config.cpp src/core/case.cpp)
target_include_directories(millsim_core PUBLIC src)
target_link_libraries(millsim_core PUBLIC tomlplusplus::tomlplusplus)

add_library(millsim_geometry src/geometry/mill.cpp src/geometry/stl_reader.cpp
            src/geometry/triangle_mesh.cpp src/geometry/mesh_contacts.cpp src/geometry/liner.cpp)
target_link_libraries(millsim_geometry PUBLIC millsim_core)

add_library(millsim_dem src/dem/particles.cpp src/dem/neighbour_list.cpp src/dem/insertion.cpp
            src/dem/pair_forces.cpp src/dem/wall_contacts.cpp src/dem/wall_forces.cpp
            src/dem/dem_solver.cpp src/dem/wear.cpp)
target_link_libraries(millsim_dem PUBLIC millsim_geometry OpenMP::OpenMP_CXX PRIVATE hwy::hwy)
# The contact loops evaluate both sides of the sliding selects in every vector lane; without
# masked instructions (AVX2) the compiler may do so only when no floating-point operation is
# assumed to trap. Values are unchanged (IEEE arithmetic, no reassociation).
target_compile_options(millsim_dem PRIVATE ${MILLSIM_ARCH_FLAGS} -fno-trapping-math)
# One target, the one the flags above enable (no run-time dispatch).
target_compile_definitions(millsim_dem PRIVATE HWY_COMPILE_ONLY_STATIC=1)

# The fluid solver; it never includes dem/ (the coupling module will see both).
file(GLOB millsim_cfd_sources CONFIGURE_DEPENDS src/cfd/*.cpp)
add_library(millsim_cfd ${millsim_cfd_sources})
target_link_libraries(millsim_cfd PUBLIC millsim_geometry OpenMP::OpenMP_CXX ${CMAKE_DL_LIBS})
# hypre and Open MPI in a plug-in, loaded only by the hypre pressure path
# (cfd/hypre_backend.hpp): a run on the multigrid path does not map their libraries.
add_library(millsim_hypre MODULE src/cfd/hypre/hypre_backend.cpp)
target_include_directories(millsim_hypre PRIVATE src)
target_include_directories(millsim_hypre SYSTEM PRIVATE ${HYPRE_INCLUDE_DIR})
target_link_libraries(millsim_hypre PRIVATE ${HYPRE_LIBRARY} MPI::MPI_C)
add_dependencies(millsim_cfd millsim_hypre)
target_compile_definitions(millsim_cfd PRIVATE
                           MILLSIM_HYPRE_PLUGIN="$<TARGET_FILE:millsim_hypre>")
# For the host's instruction set (AVX2's three-operand forms: fewer instructions in the scalar
# stencils), without contracting products into fused ones: the same roundings, the same bits as
# the baseline build (docs/performance.md).
target_compile_options(millsim_cfd PRIVATE ${MILLSIM_ARCH_FLAGS} -ffp-contract=off)

# The coupling of charge and fluid: the only module that sees both dem/ and cfd/.
file(GLOB millsim_coupling_sources CONFIGURE_DEPENDS src/coupling/*.cpp)
add_library(millsim_coupling ${millsim_coupling_sources})
target_link_libraries(millsim_coupling PUBLIC millsim_dem millsim_cfd)
# For the host's instruction set, without contracted products (the same roundings, the same bits
# as the baseline build), as the fluid.
target_compile_options(millsim_coupling PRIVATE ${MILLSIM_ARCH_FLAGS} -ffp-contract=off)

add_library(millsim_analysis src/analysis/charge_statistics.cpp src/analysis/fluid_statistics.cpp)
target_link_libraries(millsim_analysis PUBLIC millsim_dem millsim_cfd)
# The averagers bin sample points every step: for the host's instruction set (floor inlined),
# without contracting products into fused ones (the same roundings as the baseline build).
target_compile_options(millsim_analysis PRIVATE ${MILLSIM_ARCH_FLAGS} -ffp-contract=off)

add_library(millsim_io src/io/output_files.cpp src/io/vtk_writer.cpp src/io/wear_output.cpp)
target_link_libraries(millsim_io PUBLIC millsim_analysis nlohmann_json::nlohmann_json)

file(GLOB millsim_app_sources CONFIGURE_DEPENDS src/app/*_run.cpp src/app/time_loop.cpp)
add_library(millsim_app ${millsim_app_sources})
target_link_libraries(millsim_app PUBLIC millsim_io millsim_cfd millsim_coupling)
target_compile_definitions(millsim_app PRIVATE MILLSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(millsim src/app/main.cpp)
target_link_libraries(millsim PRIVATE millsim_app CLI11::CLI11)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_subdirectory(bench)
endif()

# Long forms of fluid verification tests (docs/validation.md); not part of the test suite.
add_executable(fluid_validation tools/fluid_validation.cpp)
target_link_libraries(fluid_validation PRIVATE millsim_cfd millsim_analysis)

# Morrell's and Bond's mill models over a list of speeds, for tools/morrell_comparison.py.
add_executable(morrell_table tools/morrell_table.cpp)
target_link_libraries(morrell_table PRIVATE millsim_core)

# Fluid steps timed from a saved state (docs/performance.md); not part of the test suite.
add_executable(fluid_step_bench tools/fluid_step_bench.cpp)
target_link_libraries(fluid_step_bench PRIVATE millsim_app)

# Long forms of coupling checks (docs/validation.md section 19); not part of the test suite.
add_executable(coupling_validation tools/coupling_validation.cpp)
target_link_libraries(coupling_validation PRIVATE millsim_coupling)
