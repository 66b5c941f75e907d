#pragma once
/// The bad-input check every test file needs: `call` throws InvalidInput whose message names
/// `needle` (the field or the reason).

#include <gtest/gtest.h>

#include <exception>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "dyntraj/error.hpp"

namespace dyntraj::test {

template <class F>
void expect_invalid_input(F&& call, const std::string& needle) {
  static_assert(std::is_base_of_v<std::invalid_argument, InvalidInput>);
  try {
    call();
    ADD_FAILURE() << "no exception, expected InvalidInput mentioning \"" << needle << "\"";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
        << "message \"" << e.what() << "\" does not mention \"" << needle << "\"";
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type, message: " << e.what();
  }
}

}  // namespace dyntraj::test
