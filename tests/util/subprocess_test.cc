#include "common/util/subprocess.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <string>
#include <vector>

namespace prism {
namespace {

TEST(Subprocess, ReadsWhatTheChildWritesToItsFd) {
  auto p = Subprocess::Spawn({"/bin/sh", "-c", "printf 'hello' >&3"}, 3);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  char buf[5];
  ASSERT_TRUE(ReadFully((*p)->read_fd(), buf, 5).ok());
  EXPECT_EQ(std::string(buf, 5), "hello");
  EXPECT_TRUE((*p)->Wait().ok());
}

TEST(Subprocess, ShortPipeAndExitStatusAreErrors) {
  auto p = Subprocess::Spawn({"/bin/sh", "-c", "printf 'ab' >&3; exit 3"}, 3);
  ASSERT_TRUE(p.ok());
  char buf[4];
  Status st = ReadFully((*p)->read_fd(), buf, 4);
  EXPECT_EQ(st.code(), StatusCode::kDataLoss);
  EXPECT_NE(st.message().find("2 of 4 bytes early"), std::string::npos) << st.message();
  st = (*p)->Wait();
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message().find("status 3"), std::string::npos) << st.message();
}

TEST(Subprocess, BadInputAndMissingProgram) {
  EXPECT_EQ(Subprocess::Spawn({}, 3).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Subprocess::Spawn({"/bin/true"}, 1).status().code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(Subprocess::Spawn({"/nonexistent/prism-helper"}, 3).ok());
}

TEST(Subprocess, TheGivenEnvironment) {
  const std::vector<std::string> env = {"PRISM_TEST_VAR=seven"};
  auto p = Subprocess::Spawn({"/bin/sh", "-c", "printf \"$PRISM_TEST_VAR\" >&3"}, 3, &env);
  ASSERT_TRUE(p.ok());
  char buf[5];
  ASSERT_TRUE(ReadFully((*p)->read_fd(), buf, 5).ok());
  EXPECT_EQ(std::string(buf, 5), "seven");
  EXPECT_TRUE((*p)->Wait().ok());
}

TEST(Subprocess, DestructorStopsARunningChild) {
  auto p = Subprocess::Spawn({"/bin/sleep", "60"}, 3);
  ASSERT_TRUE(p.ok());
  const pid_t pid = (*p)->pid();
  p->reset();  // terminates and reaps; a second kill finds no such process
  EXPECT_NE(kill(pid, 0), 0);
}

}  // namespace
}  // namespace prism
