#include "core/base/config.h"
#include "core/base/error.h"

#include <gtest/gtest.h>

#include "support/test_util.h"

namespace higs {
namespace {

struct Inner {
  int steps = 3;
  int width = 2;
  static Inner from_json(const Json& j, const std::string& path) {
    Inner c;
    ConfigReader r(j, path);
    r.get("steps", c.steps);
    r.get("width", c.width);
    r.finish();
    return c;
  }
  Json to_json() const { return {{"steps", steps}, {"width", width}}; }
};

// An enclosing config whose default for the section differs from Inner's own.
struct Wrapper {
  Inner inner{5, 9};
  static Wrapper from_json(const Json& j, const std::string& path) {
    Wrapper c;
    ConfigReader r(j, path);
    r.section("inner", c.inner);
    r.finish();
    return c;
  }
};

struct Outer {
  double voxel_size_m = 0.1;
  std::vector<int> dims{4, 4};
  std::string name = "a";
  Inner inner;
  static Outer from_json(const Json& j, const std::string& path) {
    Outer c;
    ConfigReader r(j, path);
    r.get("voxel_size_m", c.voxel_size_m);
    r.get("dims", c.dims);
    r.get("name", c.name);
    r.section("inner", c.inner);
    r.finish();
    return c;
  }
};

TEST(Config, IntegersOutsideTheirTypeAreRefusedNotWrapped) {
  Json j = {{"steps", 10000000000LL}};
  try {
    Inner::from_json(j, "x");
    FAIL() << "10000000000 read into an int";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'x.steps': expected integer that fits in 32 bits"), std::string::npos)
        << e.what();
  }
  j["steps"] = -2147483648LL;
  EXPECT_EQ(Inner::from_json(j, "x").steps, -2147483647 - 1);
}

TEST(Config, DefaultsWhenAbsent) {
  const Outer c = Outer::from_json(Json::object(), "grid");
  EXPECT_DOUBLE_EQ(c.voxel_size_m, 0.1);
  EXPECT_EQ(c.inner.steps, 3);
}

TEST(Config, APartialSectionKeepsTheEnclosingDefaults) {
  const Wrapper w = Wrapper::from_json({{"inner", {{"steps", 4}}}}, "w");
  EXPECT_EQ(w.inner.steps, 4);
  EXPECT_EQ(w.inner.width, 9);  // the wrapper's default, not Inner's 2
  EXPECT_EQ(Wrapper::from_json(Json::object(), "w").inner.width, 9);
}

TEST(Config, UnknownKeyNamesFullPath) {
  Json j = {{"inner", {{"stepz", 4}}}};
  try {
    Outer::from_json(j, "grid");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'grid.inner.stepz'"), std::string::npos) << e.what();
  }
}

TEST(Config, TypeErrorNamesKeyAndType) {
  Json j = {{"inner", {{"steps", 2.5}}}};
  try {
    Outer::from_json(j, "grid");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'grid.inner.steps'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("integer"), std::string::npos) << msg;
  }
  Json k = {{"dims", {1, "x"}}};
  EXPECT_THROW(Outer::from_json(k, "grid"), Error);
}

TEST(Config, OverridesParseJsonOrString) {
  Json doc = Json::object();
  apply_override(doc, "grid.voxel_size_m=0.25");
  apply_override(doc, "grid.dims=[8,2]");
  apply_override(doc, "grid.name=fine");
  apply_override(doc, "grid.inner.steps=7");
  const Outer c = Outer::from_json(doc["grid"], "grid");
  EXPECT_DOUBLE_EQ(c.voxel_size_m, 0.25);
  EXPECT_EQ(c.dims, (std::vector<int>{8, 2}));
  EXPECT_EQ(c.name, "fine");
  EXPECT_EQ(c.inner.steps, 7);
  EXPECT_THROW(apply_override(doc, "novalue"), Error);
  EXPECT_THROW(apply_override(doc, "grid.voxel_size_m.x=1"), Error);
}

TEST(Config, UnknownSectionRejected) {
  Json doc = {{"grid", Json::object()}, {"gird", Json::object()}};
  EXPECT_THROW(check_sections(doc, {"grid"}), Error);
  EXPECT_NO_THROW(check_sections(Json{{"grid", 1}}, {"grid"}));
}

}  // namespace
}  // namespace higs

namespace higs {
namespace {

TEST(Config, EffectiveConfigWrittenBesideOutput) {
  const std::string dir = test::temp_dir("effective_config");
  write_effective_config(dir, Json{{"grid", {{"voxel_size_m", 0.2}}}});
  EXPECT_DOUBLE_EQ(load_json_file(dir + "/config.json")["grid"]["voxel_size_m"].get<double>(), 0.2);
  write_effective_config(dir + "/map.higs", Json{{"a", 1}});
  EXPECT_EQ(load_json_file(dir + "/map.higs.config.json")["a"], 1);
}

}  // namespace
}  // namespace higs
