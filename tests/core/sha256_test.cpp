// SHA-256 of bytes and files (core/sha256.hpp), against the FIPS 180-2 appendix B examples.
#include "dteach/core/sha256.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "dteach/core/error.hpp"

namespace {

namespace fs = std::filesystem;
using dteach::sha256_file;
using dteach::sha256_hex;

TEST(Sha256, MatchesFips180Examples) {
  // FIPS 180-2 appendix B.1 and the empty message.
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  // B.2: 448-bit message, two blocks after padding.
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

TEST(Sha256, FileInSeveralReadsEqualsItsBytes) {
  // B.3: one million 'a' (read in 64 KiB pieces, so the blocks straddle reads).
  const fs::path p = fs::temp_directory_path() /
                     ("dteach-sha256-" + std::to_string(static_cast<long>(::getpid())));
  {
    std::ofstream out(p, std::ios::binary);
    out << std::string(1000000, 'a');
  }
  EXPECT_EQ(sha256_file(p), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  fs::remove(p);
  EXPECT_THROW(static_cast<void>(sha256_file(p)), dteach::IoError);
}

}  // namespace
