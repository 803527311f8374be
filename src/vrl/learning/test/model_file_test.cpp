#include "vrl/learning/model_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <vector>

#include "vrl/core/check.h"
#include "vrl/core/rng.h"

namespace vrl::learning {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

Model random_model(int K, std::uint64_t seed) {
  core::Rng rng(seed);
  Model m;
  m.basis = GaussianBasis(LearnerParams{}.mu);
  for (int k = 0; k < K; ++k) {
    m.basis.add({0.1 * rng.normal(), rng.normal(), 0.05 * rng.normal(), 0.1 * rng.normal()});
    m.v.push_back(-rng.uniform());
    m.w.push_back(rng.normal());
  }
  return m;
}

std::string temp_path(const char* name) {
  return (fs::temp_directory_path() / ("vrl_model_test_" + std::to_string(::getpid()) + "_" + name)).string();
}

std::string read_all(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}
void write_all(const std::string& p, const std::string& s) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(s.data(), static_cast<std::streamsize>(s.size()));
}

TEST(ModelFile, RoundTripGivesValueAndActionBitForBit) {
  const auto m = random_model(300, 5);
  const auto path = temp_path("rt.vrlm");
  save_model(m, {{"env", "sim"}, {"seed", 5}}, path);
  const auto loaded = load_model(path);
  EXPECT_EQ(loaded.header["provenance"]["env"], "sim");
  ASSERT_EQ(loaded.model.size(), 300);
  AlignedVector s1(300), s2(300);
  core::Rng rng(9);
  for (int t = 0; t < 100; ++t) {
    const State s{0.1 * rng.normal(), rng.normal(), 0.05 * rng.normal(), 0.1 * rng.normal()};
    EXPECT_EQ(value(m, s, s1.data()), value(loaded.model, s, s2.data()));
    EXPECT_EQ(actor_drive(m, s, s1.data()), actor_drive(loaded.model, s, s2.data()));
  }
  fs::remove(path);
}

std::string load_error(const std::string& path) {
  try {
    load_model(path);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ModelFile, BadFilesNameTheProblem) {
  const auto path = temp_path("bad.vrlm");
  save_model(random_model(20, 1), {}, path);
  const std::string good = read_all(path);

  write_all(path, good.substr(0, good.size() - 100));
  EXPECT_THAT(load_error(path), HasSubstr("truncated"));

  std::string flipped = good;
  flipped[flipped.size() - 50] ^= 0x10;
  write_all(path, flipped);
  EXPECT_THAT(load_error(path), HasSubstr("checksum mismatch"));

  std::string version = good;
  version[8] = 7;
  write_all(path, version);
  EXPECT_THAT(load_error(path), HasSubstr("format version 7 is not supported"));

  write_all(path, "hello, this is not a model at all");
  EXPECT_THAT(load_error(path), HasSubstr("not a vrl model file"));

  EXPECT_THAT(load_error(temp_path("missing.vrlm")), HasSubstr("cannot open"));
  fs::remove(path);
}

// save_model writes whatever it is given with a valid checksum, so these files are well formed
// and only their values are absurd: the loader refuses them instead of aborting a run later
TEST(ModelFile, AbsurdValuesWithAValidChecksumAreRefused) {
  const auto path = temp_path("absurd.vrlm");
  const auto error_with = [&](auto change) {
    Model m = random_model(5, 2);
    change(m);
    save_model(m, {}, path);
    return load_error(path);
  };
  const auto with_centre = [](double x) {
    return [x](Model& m) {
      Model out;
      out.basis = GaussianBasis(m.basis.mu());
      for (int k = 0; k < m.size(); ++k) {
        auto c = m.basis.centre(k);
        if (k == 3) c[2] = x;
        out.basis.add(c);
      }
      out.v = m.v;
      out.w = m.w;
      m = std::move(out);
    };
  };
  EXPECT_THAT(error_with(with_centre(std::nan(""))), HasSubstr("unit 3 has centre x = nan"));
  EXPECT_THAT(error_with(with_centre(1e300)), HasSubstr("unit 3 has centre x = 1e+300, outside [-1000000, 1000000]"));
  EXPECT_THAT(error_with([](Model& m) { m.v[1] = 1e300; }), HasSubstr("unit 1 has critic weight 1e+300"));
  EXPECT_THAT(error_with([](Model& m) { m.w[4] = std::nan(""); }), HasSubstr("actor weight is not finite"));
  EXPECT_THAT(error_with([](Model& m) {
                State mu = m.basis.mu();
                mu[0] = 1e200;
                m.basis = GaussianBasis(mu);
                for (int k = 0; k < 5; ++k) m.basis.add({0, 0, 0, 0});
              }),
              HasSubstr("mu[0] (theta) is 1e+200"));
  EXPECT_EQ(error_with([](Model&) {}), "");
  fs::remove(path);
}

// what the path is, is checked before it is opened or read: a folder or a device is named as
// such at once (/dev/zero was read for 1.9 GB, a folder ended in an abort), and a FIFO does not
// block the open forever
TEST(ModelFile, OnlyARegularFileIsOpened) {
  EXPECT_THAT(load_error(fs::temp_directory_path().string()), HasSubstr("is a folder, not a model file"));
  EXPECT_THAT(load_error("/dev/zero"), HasSubstr("not a regular file"));

  const auto fifo = temp_path("fifo.vrlm");
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  auto error = std::async(std::launch::async, [&] { return load_error(fifo); });
  if (error.wait_for(std::chrono::seconds(20)) != std::future_status::ready) {
    // the open blocks on a writer: be one, so that the test fails instead of hanging
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) ::close(fd);
  }
  EXPECT_THAT(error.get(), HasSubstr("not a regular file"));
  fs::remove(fifo);
}

// a failed write leaves neither a half-written model nor its temporary
TEST(ModelFile, AFailedSaveLeavesNoTemporary) {
  const auto path = temp_path("full.vrlm");
  fs::remove(path + ".tmp");
  fs::create_symlink("/dev/full", path + ".tmp");
  EXPECT_THROW(save_model(random_model(20, 1), {}, path), core::InputError);
  EXPECT_FALSE(fs::exists(fs::symlink_status(path + ".tmp")));
  EXPECT_FALSE(fs::exists(path));
}

}  // namespace
}  // namespace vrl::learning
