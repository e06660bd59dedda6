#include <gfxcore/build_info.h>
#include <gfxcore/cpu.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>

using namespace gfxcore;

TEST(Cpu, ParseAndName) {
  EXPECT_EQ(parse_isa("scalar"), Isa::scalar);
  EXPECT_EQ(parse_isa("avx2"), Isa::avx2);
  EXPECT_EQ(parse_isa("avx512"), Isa::avx512);
  EXPECT_STREQ(isa_name(Isa::avx2), "avx2");
  EXPECT_STREQ(isa_name(Isa::avx512), "avx512");
  EXPECT_THROW(parse_isa("avx512f"), std::invalid_argument);
  EXPECT_THROW(parse_isa(nullptr), std::invalid_argument);
}

// Issue 22: an unknown GFXCORE_ISA was read as scalar without a word.
TEST(Cpu, EnvironmentProblemNamesTheValue) {
  const char* before = std::getenv("GFXCORE_ISA");
  const std::string saved = before ? before : "";
  ::setenv("GFXCORE_ISA", "avx3", 1);
  const std::string why = isa_environment_problem();
  EXPECT_NE(why.find("GFXCORE_ISA"), std::string::npos) << why;
  EXPECT_NE(why.find("'avx3'"), std::string::npos) << why;
  ::setenv("GFXCORE_ISA", "avx2", 1);
  EXPECT_EQ(isa_environment_problem(), "");
  ::unsetenv("GFXCORE_ISA");
  EXPECT_EQ(isa_environment_problem(), "");
  if (before) ::setenv("GFXCORE_ISA", saved.c_str(), 1);
}

TEST(Cpu, CapNeverExceedsSupport) {
  set_max_isa(Isa::scalar);
  EXPECT_EQ(active_isa(), Isa::scalar);
  set_max_isa(Isa::avx2);
  EXPECT_EQ(active_isa(), std::min(Isa::avx2, supported_isa()));
  set_max_isa(Isa::avx512);
  EXPECT_EQ(active_isa(), supported_isa());
}

TEST(Cpu, AvxSupportMatchesCompiler) {
  // Independent check of the CPUID/XGETBV detection: GCC's own runtime test.
#if defined(__x86_64__)
  const bool gcc_avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  const bool gcc_avx512 = gcc_avx2 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
                          __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw");
  const BuildInfo& b = build_info();
  const Isa expected = gcc_avx512 && b.avx512_kernels ? Isa::avx512
                       : gcc_avx2 && b.avx2_kernels  ? Isa::avx2
                                                     : Isa::scalar;
  EXPECT_EQ(supported_isa(), expected);
#else
  EXPECT_EQ(supported_isa(), Isa::scalar);
#endif
}

TEST(BuildInfo, Versions) {
  const BuildInfo& b = build_info();
  EXPECT_EQ(std::string(b.version).empty(), false);
  EXPECT_FALSE(std::string(b.tbb).empty());
  if (std::string(b.embree).empty()) {
    EXPECT_STREQ(embree_runtime_version(), "");
  } else {
    // The Embree library loaded at run time is the one built against.
    EXPECT_STREQ(embree_runtime_version(), b.embree);
  }
}
