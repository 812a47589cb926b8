#pragma once
// Shared assertions: a call throws the given error type with a message containing a fragment.

#include <furrow/core/error.h>

#include <gtest/gtest.h>

#include <string>
#include <utility>

namespace furrow::test {

template <typename Error, typename F>
void expect_error(F&& f, const std::string& fragment) {
  try {
    f();
    FAIL() << "no error; expected '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

/// InvalidInput with `fragment` in its message.
template <typename F>
void expect_invalid(F&& f, const std::string& fragment) {
  expect_error<InvalidInput>(std::forward<F>(f), fragment);
}

/// IoError with `fragment` in its message.
template <typename F>
void expect_io_error(F&& f, const std::string& fragment) {
  expect_error<IoError>(std::forward<F>(f), fragment);
}

}  // namespace furrow::test
