#pragma once
// Shared assertion: a call throws InvalidInput whose message contains a fragment.

#include <furrow/core/error.h>

#include <gtest/gtest.h>

#include <string>

namespace furrow::test {

template <typename F>
void expect_invalid(F&& f, const std::string& fragment) {
  try {
    f();
    FAIL() << "no error; expected '" << fragment << "'";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

}  // namespace furrow::test
