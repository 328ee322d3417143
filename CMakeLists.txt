cmake_minimum_required(VERSION 3.25)
# C is enabled as well: ITK's CMake configuration needs it.
project(tvcast VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TVCAST_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TVCAST_BUILD_TESTS "Build the GoogleTest binary" ON)
option(TVCAST_PYTHON "Build the Python module (python/; needs pybind11-dev and python3-dev)" ON)
option(TVCAST_FUZZ "Build the libFuzzer harnesses (tests/fuzz; needs clang++-14 and libfuzzer-14-dev)" OFF)
if(TVCAST_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(TVCAST_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TVCAST_FUZZ needs clang (configure with -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14)")
  endif()
  # Coverage for libFuzzer, and ASan/UBSan, in every translation unit the harnesses link.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(TVCAST_PYTHON)
  # The static libraries below are linked into the Python extension as well.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

find_package(Threads REQUIRED)
find_package(TBB REQUIRED)  # oneTBB: the parallel loops (src/core/parallel.cpp)
find_package(ZLIB REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# Google Highway: the SIMD sampling kernel (src/render/sample_kernel.cpp), one build per target
# (SSE4, AVX2, AVX-512), chosen at run time.
find_package(hwy REQUIRED)
# OpenImageIO by hand: Debian 12's OpenImageIO CMake target names /usr/include/opencv4, which only
# libopencv-dev provides, and tvcast needs none of OpenCV.
find_path(OIIO_INCLUDE_DIR OpenImageIO/imageio.h REQUIRED)
find_library(OIIO_LIBRARY OpenImageIO REQUIRED)
find_library(OIIO_UTIL_LIBRARY OpenImageIO_Util REQUIRED)
add_library(tvcast_oiio INTERFACE)
target_include_directories(tvcast_oiio SYSTEM INTERFACE ${OIIO_INCLUDE_DIR})
target_link_libraries(tvcast_oiio INTERFACE ${OIIO_LIBRARY} ${OIIO_UTIL_LIBRARY})
find_package(ITK REQUIRED COMPONENTS ITKCommon ITKIOImageBase ITKIONIFTI ITKIOGDCM ITKIOTransformBase
  ITKIOTransformInsightLegacy ITKIOTransformHDF5 ITKIOTransformMatlab ITKTransform ITKRegistrationMethodsv4
  ITKMetricsv4 ITKOptimizersv4 ITKSmoothing ITKImageGrid)

# No FMA contraction: every method must composite with the same arithmetic, bit for bit.
# x86-64-v2 (SSE4.2, POPCNT; no FMA) for the TRL's and the cell grid's bit ranks.
add_compile_options(-ffp-contract=off)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_compile_options(-march=x86-64-v2)
endif()
set(TVCAST_WARNINGS -Wall -Wextra -Wpedantic -Wno-missing-field-initializers)

# ---- zstd (block payloads of the out-of-core store) -------------------------
find_path(ZSTD_INCLUDE_DIR zstd.h REQUIRED)
find_library(ZSTD_LIBRARY zstd REQUIRED)

# ---- FFmpeg's libraries (the videos, src/output/video_writer.cpp) -----------------------
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)

# ---- core: src/, in rooms (README, "Layout"); no ITK headers -------------------
file(GLOB_RECURSE TVCAST_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(tvcast_core STATIC ${TVCAST_CORE_SOURCES})
target_include_directories(tvcast_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(tvcast_core PUBLIC glm::glm nlohmann_json::nlohmann_json Threads::Threads TBB::tbb
  PRIVATE tvcast_oiio ${ZSTD_LIBRARY} hwy::hwy PkgConfig::FFMPEG)
target_include_directories(tvcast_core PRIVATE ${ZSTD_INCLUDE_DIR})
target_compile_options(tvcast_core PRIVATE ${TVCAST_WARNINGS})
target_compile_definitions(tvcast_core PUBLIC TVCAST_VERSION="${PROJECT_VERSION}"
  GLM_FORCE_XYZW_ONLY)

# ---- modalities: loaders, presets, phantoms --------------------------------
file(GLOB TVCAST_MODALITY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/modalities/*.cpp)
add_library(tvcast_modalities STATIC ${TVCAST_MODALITY_SOURCES})
target_include_directories(tvcast_modalities PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/modalities)
target_link_libraries(tvcast_modalities PUBLIC tvcast_core tvcast_registration PRIVATE ${ITK_LIBRARIES} gdcmMSFF ZLIB::ZLIB)
find_path(GDCM_INCLUDE_DIR gdcmUIDGenerator.h PATH_SUFFIXES gdcm-3.0 REQUIRED)
target_include_directories(tvcast_modalities SYSTEM PRIVATE ${ITK_INCLUDE_DIRS} ${GDCM_INCLUDE_DIR})
target_compile_options(tvcast_modalities PRIVATE ${TVCAST_WARNINGS})

# ---- registration: transforms ----------------------------------------------
file(GLOB TVCAST_REGISTRATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/registration/*.cpp)
add_library(tvcast_registration STATIC ${TVCAST_REGISTRATION_SOURCES})
target_include_directories(tvcast_registration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/registration)
target_link_libraries(tvcast_registration PUBLIC tvcast_core PRIVATE ${ITK_LIBRARIES})
target_include_directories(tvcast_registration SYSTEM PRIVATE ${ITK_INCLUDE_DIRS})
target_compile_options(tvcast_registration PRIVATE ${TVCAST_WARNINGS})

# ---- the executable: app/ (the CLI's commands, the benches) ---------------------
find_package(CLI11 CONFIG REQUIRED)
# The commands and benches are a library the executable and the Python module share.
file(GLOB TVCAST_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp)
list(REMOVE_ITEM TVCAST_APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/app/main.cpp)
add_library(tvcast_app STATIC ${TVCAST_APP_SOURCES})
target_include_directories(tvcast_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/app)
target_link_libraries(tvcast_app PUBLIC tvcast_modalities tvcast_registration tvcast_core CLI11::CLI11)
target_compile_options(tvcast_app PRIVATE ${TVCAST_WARNINGS})
add_executable(tvcast ${CMAKE_CURRENT_SOURCE_DIR}/app/main.cpp)
target_link_libraries(tvcast PRIVATE tvcast_app)
target_compile_options(tvcast PRIVATE ${TVCAST_WARNINGS})

# ---- layout_probe: bench/layout/ (the issue's bricked-layout question, measured) ---------
add_executable(layout_probe ${CMAKE_CURRENT_SOURCE_DIR}/bench/layout/layout_probe.cpp)
target_include_directories(layout_probe PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(layout_probe PRIVATE tvcast_core hwy::hwy)
target_compile_options(layout_probe PRIVATE ${TVCAST_WARNINGS})

# ---- tvcast-mpi: mpi/ (docs/mpi.md); the plain tvcast needs no MPI ---------------------
option(TVCAST_MPI "Build tvcast-mpi (mpi/; needs libopenmpi-dev)" ON)
if(TVCAST_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  file(GLOB TVCAST_MPI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mpi/*.cpp)
  add_executable(tvcast-mpi ${TVCAST_MPI_SOURCES})
  target_link_libraries(tvcast-mpi PRIVATE tvcast_app MPI::MPI_CXX)
  target_compile_options(tvcast-mpi PRIVATE ${TVCAST_WARNINGS})
endif()

# ---- the Python module: python/ (docs/python.md) -------------------------------
# build/python/tvcast/ holds the package: its Python files, copied, and the extension _core.
if(TVCAST_PYTHON)
  # Debian's interpreter, whose packages (numpy, nibabel, pytest) the module and its tests use.
  set(Python3_EXECUTABLE /usr/bin/python3)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  # NO_EXTRAS: no link-time optimisation of the whole core (minutes on CI's two cores).
  pybind11_add_module(tvcast_python MODULE NO_EXTRAS ${CMAKE_CURRENT_SOURCE_DIR}/python/tvcast_module.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/python/array_source.cpp)
  target_link_libraries(tvcast_python PRIVATE tvcast_app)
  target_compile_options(tvcast_python PRIVATE ${TVCAST_WARNINGS})
  set(TVCAST_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/tvcast)
  set_target_properties(tvcast_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${TVCAST_PYTHON_DIR})
  file(GLOB TVCAST_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/tvcast/*.py)
  set(copied "")
  foreach(f ${TVCAST_PYTHON_FILES})
    get_filename_component(n ${f} NAME)
    add_custom_command(OUTPUT ${TVCAST_PYTHON_DIR}/${n} DEPENDS ${f}
      COMMAND ${CMAKE_COMMAND} -E copy ${f} ${TVCAST_PYTHON_DIR}/${n})
    list(APPEND copied ${TVCAST_PYTHON_DIR}/${n})
  endforeach()
  add_custom_target(tvcast_python_files ALL DEPENDS ${copied})
endif()

# ---- tests -------------------------------------------------------------------
if(TVCAST_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB TVCAST_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/*.cpp)
  add_executable(tvcast_tests ${TVCAST_TEST_SOURCES})
  target_link_libraries(tvcast_tests PRIVATE tvcast_modalities tvcast_registration tvcast_core
    GTest::gtest GTest::gtest_main)
  target_compile_definitions(tvcast_tests PRIVATE
    TVCAST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
    TVCAST_BINARY="$<TARGET_FILE:tvcast>")
  add_dependencies(tvcast_tests tvcast)
  gtest_discover_tests(tvcast_tests DISCOVERY_TIMEOUT 60)
  # Every include in src/ points to its own room or below (scripts/check-layers).
  add_test(NAME Layout.HeadersPointOnlyDownward
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check-layers ${CMAKE_CURRENT_SOURCE_DIR})
  if(TVCAST_PYTHON)
    # The Python tests (pytest), one ctest entry per file so that ctest -j spreads them.
    file(GLOB TVCAST_PYTEST_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/tests/test_*.py)
    foreach(f ${TVCAST_PYTEST_FILES})
      get_filename_component(n ${f} NAME_WE)
      add_test(NAME Python.${n} COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${f})
      set_tests_properties(Python.${n} PROPERTIES ENVIRONMENT
        "PYTHONPATH=${CMAKE_BINARY_DIR}/python;TVCAST_BINARY=$<TARGET_FILE:tvcast>;TVCAST_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR};TVCAST_MPI_BINARY=$<$<BOOL:${TVCAST_MPI}>:$<TARGET_FILE:tvcast-mpi>>")
    endforeach()
  endif()
  add_test(NAME Layout.CheckerFindsAnUpwardInclude
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check-layers --self-test)
endif()

# ---- fuzzing: tests/fuzz (docs/fuzzing.md) -----------------------------------------
# Every harness is built twice: a replay binary (this compiler, run by ctest over the committed
# corpus) and, with TVCAST_FUZZ, a libFuzzer binary (clang) that scripts/fuzz runs.
set(TVCAST_FUZZ_HARNESSES study nifti dicom transform store)
if(TVCAST_FUZZ)
  foreach(t tvcast_modalities tvcast_registration)
    target_compile_options(${t} PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/itk_clang_compat.h)
  endforeach()
endif()
foreach(h ${TVCAST_FUZZ_HARNESSES})
  set(sources ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/fuzz_${h}.cpp)
  # A harness's seeds that are images are written by its replay binary (--write-seeds), not committed.
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/${h}_seeds.cpp)
    list(APPEND sources ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/${h}_seeds.cpp)
  endif()
  if(TVCAST_BUILD_TESTS OR TVCAST_FUZZ)
    add_executable(fuzz_replay_${h} ${sources} ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/replay_main.cpp)
    target_link_libraries(fuzz_replay_${h} PRIVATE tvcast_modalities tvcast_registration tvcast_core)
    target_include_directories(fuzz_replay_${h} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz)
    add_test(NAME Fuzz.ReplayCorpus.${h}
      COMMAND fuzz_replay_${h} --with-seeds ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/corpus/${h})
  endif()
  if(TVCAST_FUZZ)
    add_executable(fuzz_${h} ${sources})
    target_link_libraries(fuzz_${h} PRIVATE tvcast_modalities tvcast_registration tvcast_core)
    target_include_directories(fuzz_${h} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz)
    target_compile_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
