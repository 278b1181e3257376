// The dataset as bytes (core/cgpmpi): what rank 0 sends to the ranks that never open the
// project must come back bit for bit, and anything else is refused with a message.
#include <handeye/cgpmpi/transport.h>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cstdlib>
#include <cstring>

using namespace handeye;
using namespace handeye::cgp;

namespace {

Dataset dataset() {
  std::vector<LabelledImage> images;
  for (int i = 0; i < 3; ++i) {
    cv::RNG rng(static_cast<std::uint64_t>(i) + 5);
    LabelledImage li;
    li.name = i == 0 ? "first" : i == 1 ? "zweites Bild" : "v";
    li.validation = i == 2;
    li.image = cv::Mat(24, 32, CV_8UC3);
    rng.fill(li.image, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(255));
    li.mask = cv::Mat::zeros(24, 32, CV_8UC1);
    cv::rectangle(li.mask, cv::Rect(3 + i, 4, 9, 7), cv::Scalar(255), cv::FILLED);
    images.push_back(li);
  }
  auto d = makeDataset(images);
  EXPECT_TRUE(d.ok()) << d.message();
  return d.value();
}

bool same(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y)
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  return true;
}

void expectSame(const std::vector<Sample>& a, const std::vector<Sample>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].name, b[i].name);
    EXPECT_TRUE(same(a[i].mask, b[i].mask)) << a[i].name;
    for (size_t k = 0; k < a[i].inputs.size(); ++k)
      EXPECT_TRUE(same(a[i].inputs[k], b[i].inputs[k])) << a[i].name << " plane " << k;
  }
}

}  // namespace

TEST(DatasetBytes, RoundTripIsExact) {
  const Dataset d = dataset();
  ASSERT_EQ(d.train.size(), 2u);
  ASSERT_EQ(d.validation.size(), 1u);
  const std::string bytes = cgpmpi::packDataset(d);
  auto back = cgpmpi::unpackDataset(bytes);
  ASSERT_TRUE(back.ok()) << back.message();
  expectSame(d.train, back->train);
  expectSame(d.validation, back->validation);
  // The same numbers: every image scores the same genome alike.
  EvolveParams p;
  p.nodes = 20;
  auto spec = mutationSpec(p);
  ASSERT_TRUE(spec.ok());
  Rng rng(11);
  for (int k = 0; k < 5; ++k) {
    const Genome g = randomGenome(*spec, rng);
    const Score a = scoreGenome(g, d.train), b = scoreGenome(g, back->train);
    EXPECT_EQ(a.fitness, b.fitness);
    EXPECT_EQ(a.confusion.tp, b.confusion.tp);
  }
}

TEST(DatasetBytes, MalformedBytesAreRefused) {
  const std::string bytes = cgpmpi::packDataset(dataset());
  EXPECT_EQ(cgpmpi::unpackDataset("nonsense").message(), "the dataset sent by rank 0 is not a handeye dataset");
  EXPECT_EQ(cgpmpi::unpackDataset(bytes.substr(0, bytes.size() / 2)).message(),
            "the dataset sent by rank 0 is malformed");
  EXPECT_EQ(cgpmpi::unpackDataset(bytes + "x").message(), "the dataset sent by rank 0 has trailing bytes");
}

TEST(Launcher, RankComesFromTheLaunchersEnvironment) {
  unsetenv("OMPI_COMM_WORLD_RANK");
  unsetenv("PMIX_RANK");
  unsetenv("PMI_RANK");
  EXPECT_FALSE(cgpmpi::launchedByMpi());
  EXPECT_EQ(cgpmpi::launcherRank(), -1);
  EXPECT_FALSE(cgpmpi::Session::start().ok());
  setenv("PMIX_RANK", "3", 1);
  EXPECT_TRUE(cgpmpi::launchedByMpi());
  EXPECT_EQ(cgpmpi::launcherRank(), 3);
  setenv("PMIX_RANK", "x", 1);
  EXPECT_EQ(cgpmpi::launcherRank(), -1);
  unsetenv("PMIX_RANK");
}
