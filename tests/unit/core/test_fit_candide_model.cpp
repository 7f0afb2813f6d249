// Candide-3 loading and the AU / landmark mappings built from config/.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "fit/candide_model.h"

namespace mien::fit {
namespace {

const std::string kConfig = std::string(MIEN_SOURCE_DIR) + "/config/";

class CandideModelTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = new CandideModel(parseCandide(readTextFile(kConfig + "candide3.wfm"), "candide3.wfm"));
  }
  static void TearDownTestSuite() { delete model_; }
  static CandideModel* model_;
};
CandideModel* CandideModelTest::model_ = nullptr;

TEST_F(CandideModelTest, HasTheCountsOfCandide316) {
  EXPECT_EQ(model_->vertices.size(), 113u);
  EXPECT_EQ(model_->triangles.size(), 184u);
  EXPECT_EQ(model_->animationUnits.size(), 65u);  // 11 AUVs + 54 FAPs
  EXPECT_EQ(model_->shapeUnits.size(), 14u);
  EXPECT_EQ(model_->animationUnits.front().name, "AUV0");
  ASSERT_NE(model_->findAnimationUnit("FAP3"), nullptr);  // written "# FAP 3 open_jaw"
  ASSERT_NE(model_->findAnimationUnit("FAP31"), nullptr);
  EXPECT_EQ(model_->shapeUnits.front().name, "Head height");
}

TEST_F(CandideModelTest, ReadsValuesExactly) {
  // Vertex 31 is "0.246000 -0.461000 -0.000000" and AUV2 moves it by (0.09, 0, -0.09).
  EXPECT_FLOAT_EQ(model_->vertices[31].x, 0.246f);
  EXPECT_FLOAT_EQ(model_->vertices[31].y, -0.461f);
  const ModelUnit* auv2 = model_->findAnimationUnit("AUV2");
  ASSERT_NE(auv2, nullptr);
  ASSERT_EQ(auv2->deltas.size(), 18u);
  EXPECT_EQ(auv2->deltas[0].vertex, 31);
  EXPECT_FLOAT_EQ(auv2->deltas[0].delta.x, 0.09f);
  EXPECT_FLOAT_EQ(auv2->deltas[0].delta.z, -0.09f);
}

TEST_F(CandideModelTest, SidedAusMoveOnlyTheirSide) {
  const AuBasis b = buildAuBasis(*model_, readTextFile(kConfig + "candide3_aus.txt"), "aus");
  for (Au au : {Au::LEC, Au::LBV, Au::LBI, Au::LCV}) {
    for (size_t v = 0; v < model_->vertices.size(); ++v) {
      const Vec3f d = b.au[index(au)][v];
      if (model_->vertices[v].x < -1e-6f) {
        EXPECT_EQ(d.y, 0.f) << name(au) << " moves vertex " << v << " on the right";
      }
    }
  }
  // Closing the left eye brings its upper lid (vertex 97, x > 0) down by 0.045.
  EXPECT_FLOAT_EQ(b.au[index(Au::LEC)][97].y, -0.045f);
  EXPECT_FLOAT_EQ(b.au[index(Au::REC)][97].y, 0.f);
  // LCV is the negated depressor: +1 lifts the left corner (vertex 31).
  EXPECT_FLOAT_EQ(b.au[index(Au::LCV)][31].y, 0.14f);
  // Left + right of a bilateral unit is the whole unit (midline vertices split).
  for (size_t v = 0; v < model_->vertices.size(); ++v) {
    const float sum = b.au[index(Au::LEC)][v].y + b.au[index(Au::REC)][v].y;
    float whole = 0;
    for (const auto& d : model_->findAnimationUnit("AUV6")->deltas) {
      if (d.vertex == int(v)) whole += d.delta.y;
    }
    EXPECT_NEAR(sum, whole, 1e-6f) << "vertex " << v;
  }
}

TEST_F(CandideModelTest, LandmarkMapIsConsistent) {
  const auto map =
      parseLandmarkMap(*model_, readTextFile(kConfig + "candide3_landmarks.txt"), "lm");
  EXPECT_GE(map.size(), 40u);
  // The person's left eye (dlib 42-47) maps to vertices with x > 0, the right
  // eye (36-41) to x < 0.
  for (const auto& lv : map) {
    const float x = model_->vertices[lv.vertex].x;
    if (lv.landmark >= 42 && lv.landmark <= 47) {
      EXPECT_GT(x, 0.f) << lv.landmark;
    }
    if (lv.landmark >= 36 && lv.landmark <= 41) {
      EXPECT_LT(x, 0.f) << lv.landmark;
    }
    if (lv.landmark == 54) {
      EXPECT_GT(x, 0.f);  // left mouth corner
    }
    if (lv.landmark == 48) {
      EXPECT_LT(x, 0.f);
    }
  }
}

void expectError(const std::string& text, const std::string& needle) {
  try {
    parseCandide(text, "bad.wfm");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(CandideParse, RejectsMalformedFilesWithTheLine) {
  expectError("", "no vertices");
  expectError("# VERTEX LIST:\n2\n0 0 0\n", "bad.wfm:3");  // ends inside the list
  expectError("# VERTEX LIST:\n1\n0 0 x\n", "bad.wfm:3: expected three vertex coordinates");
  expectError("# VERTEX LIST:\n1\n0 0 1e30\n", "bad coordinate");
  expectError("# VERTEX LIST:\n1\n0 0 0\n# FACE LIST:\n1\n0 0 5\n", "face vertex out of range");
  expectError("# VERTEX LIST:\n999999999\n", "count out of range");
  expectError("# VERTEX LIST:\n1\n0 0 0\n# ANIMATION UNITS LIST:\n1\n# AUV0 x\n1\n7 0 1 0\n",
              "unit vertex out of range");
  expectError("1 2 3\n", "data before the vertex list");
}

TEST(CandideParse, RejectsBadMappings) {
  const CandideModel m = parseCandide(readTextFile(kConfig + "candide3.wfm"), "c");
  EXPECT_THROW(buildAuBasis(m, "LBV AUV5 left 1.0\n", "map"), std::runtime_error);  // AUs missing
  EXPECT_THROW(buildAuBasis(m, "XYZ AUV5 left 1.0\n", "map"), std::runtime_error);
  EXPECT_THROW(buildAuBasis(m, "LBV AUV99 left 1.0\n", "map"), std::runtime_error);
  EXPECT_THROW(buildAuBasis(m, "LBV AUV5 up 1.0\n", "map"), std::runtime_error);
  EXPECT_THROW(parseLandmarkMap(m, "68 1 1\n", "lm"), std::runtime_error);
  EXPECT_THROW(parseLandmarkMap(m, "1 500 1\n", "lm"), std::runtime_error);
  EXPECT_THROW(parseLandmarkMap(m, "1 1 0\n", "lm"), std::runtime_error);
  EXPECT_THROW(readTextFile("/no/such/file"), std::runtime_error);
}

TEST(CandideParse, ALandmarkMapCutShortIsRefusedNamingTheAuItLeavesBlind) {
  const CandideModel m = parseCandide(readTextFile(kConfig + "candide3.wfm"), "c");
  const AuBasis aus = buildAuBasis(m, readTextFile(kConfig + "candide3_aus.txt"), "aus");
  const std::string text = readTextFile(kConfig + "candide3_landmarks.txt");
  EXPECT_NO_THROW(checkLandmarkMapCoversAus(aus, parseLandmarkMap(m, text, "lm"), "lm"));
  // Half the file, as a cut copy leaves it: the jaw and the brows, no eyes
  // or mouth. It parses, but the fit could not see the eyes close.
  const std::string half = text.substr(0, text.size() / 2);
  const auto cut = parseLandmarkMap(m, half.substr(0, half.rfind('\n') + 1), "lm");
  EXPECT_LT(cut.size(), 30u);
  try {
    checkLandmarkMapCoversAus(aus, cut, "candide3_landmarks.txt");
    FAIL() << "a map without the eyes and mouth was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(
                  "candide3_landmarks.txt: the landmarks mapped cannot show AU ", 0),
              0u)
        << e.what();
  }
}

}  // namespace
}  // namespace mien::fit
