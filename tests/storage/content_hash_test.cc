// Tests for storage/content_hash.h: published XXH3-128 vectors and the text form.
#include "storage/content_hash.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace mocapdb {
namespace {

TEST(ContentHashTest, EmptyInputGivesPublishedVector) {
  // XXH3_128bits("", seed 0) = {high 0x99aa06d3014798d8, low 0x6001c324468d497f}.
  EXPECT_EQ(ContentHash(""), "99aa06d3014798d86001c324468d497f");
}

TEST(ContentHashTest, KnownShortInput) {
  EXPECT_EQ(ContentHash("abc"), "06b05ab6733a618578af5f94892f3950");
}

TEST(ContentHashTest, IsLowercaseHexOf32Characters) {
  for (const std::string& input :
       {std::string("a"), std::string("walk.bvh"), std::string(10000, 'x')}) {
    const std::string hash = ContentHash(input);
    ASSERT_EQ(hash.size(), 32u) << input;
    EXPECT_EQ(hash.find_first_not_of("0123456789abcdef"), std::string::npos) << hash;
  }
}

TEST(ContentHashTest, StableAndSensitiveToEveryByte) {
  std::string bytes(4096, '\0');
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 31 + 7);
  const std::string reference = ContentHash(bytes);
  EXPECT_EQ(ContentHash(bytes), reference);
  std::set<std::string> seen = {reference};
  for (size_t i = 0; i < bytes.size(); i += 97) {
    std::string changed = bytes;
    changed[i] = static_cast<char>(changed[i] ^ 1);
    EXPECT_TRUE(seen.insert(ContentHash(changed)).second) << "byte " << i;
  }
  // Embedded NULs count: the hash is of the bytes, not of a C string.
  EXPECT_NE(ContentHash(std::string("a\0b", 3)), ContentHash("a"));
}

}  // namespace
}  // namespace mocapdb
