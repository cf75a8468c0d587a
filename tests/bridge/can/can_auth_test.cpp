// CAN frame authentication on bytes (no sockets): the key file, the MAC against OpenSSL's
// own CMAC, wrong keys and flipped bits, replays, the freshness window and its wrap, and no
// allocation on the tick path (part of can_codec_test).
#include <gtest/gtest.h>
#include <openssl/core_names.h>
#include <openssl/evp.h>
#include <openssl/params.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>

#include "dexphase/bridge/can/auth.hpp"
#include "dexphase/bridge/can/codec.hpp"
#include "support/alloc_counter.hpp"

namespace {

using namespace dexphase::bridge::can;

constexpr const char* kKeyHex = "000102030405060708090a0b0c0d0e0f";
constexpr const char* kOtherHex = "ffeeddccbbaa99887766554433221100";

CanKey key(const char* hex) { return parse_key_text(hex, "test"); }

// OpenSSL's CMAC of (id, len, data, freshness), computed from scratch
std::vector<std::uint8_t> reference_cmac(const CanKey& k, std::uint32_t id, int len, const std::uint8_t* data,
                                         std::uint64_t fv) {
  std::vector<std::uint8_t> in;
  for (int i = 0; i < 4; ++i) in.push_back(static_cast<std::uint8_t>(id >> (8 * i)));
  in.push_back(static_cast<std::uint8_t>(len));
  in.insert(in.end(), data, data + len);
  for (int i = 0; i < 8; ++i) in.push_back(static_cast<std::uint8_t>(fv >> (8 * i)));
  EVP_MAC* mac = EVP_MAC_fetch(nullptr, "CMAC", nullptr);
  EVP_MAC_CTX* ctx = EVP_MAC_CTX_new(mac);
  char cipher[16];
  std::snprintf(cipher, sizeof cipher, "%s", k.size == 32 ? "AES-256-CBC" : "AES-128-CBC");
  const OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_CIPHER, cipher, 0),
                               OSSL_PARAM_construct_end()};
  std::vector<std::uint8_t> out(16);
  std::size_t n = 0;
  EXPECT_EQ(EVP_MAC_init(ctx, k.bytes.data(), static_cast<std::size_t>(k.size), params), 1);
  EXPECT_EQ(EVP_MAC_update(ctx, in.data(), in.size()), 1);
  EXPECT_EQ(EVP_MAC_final(ctx, out.data(), &n, out.size()), 1);
  EVP_MAC_CTX_free(ctx);
  EVP_MAC_free(mac);
  return out;
}

canfd_frame fd_command(std::uint32_t id, int len, std::uint8_t fill) {
  canfd_frame f{};
  f.can_id = id;
  f.len = static_cast<std::uint8_t>(len);
  f.flags = CANFD_FDF | CANFD_BRS;
  for (int i = 0; i < 28; ++i) f.data[i] = static_cast<std::uint8_t>(fill + i);
  return f;
}

canfd_frame session_frame(SessionMsg::Kind kind, std::uint32_t sid) {
  SessionMsg m;
  m.kind = kind;
  m.session_id = sid;
  canfd_frame f;
  encode_session(id::kSession, m, f);
  return f;
}

std::string write_file(const std::string& name, const std::string& text, mode_t mode) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  ::chmod(path.c_str(), mode);
  return path;
}

TEST(CanAuth, KeyFiles) {
  const std::string good = write_file("key_good", "# the hand's key\n\n  " + std::string(kKeyHex) + "  \n", 0600);
  KeyFile k = read_key_file(good);
  EXPECT_EQ(k.key.size, 16);
  EXPECT_EQ(k.key.bytes[0], 0x00);
  EXPECT_EQ(k.key.bytes[15], 0x0f);
  EXPECT_TRUE(k.warning.empty()) << k.warning;
  const std::string k256 = write_file("key_256", std::string(kKeyHex) + kOtherHex + "\n", 0644);
  k = read_key_file(k256);
  EXPECT_EQ(k.key.size, 32);
  EXPECT_EQ(k.key.bytes[16], 0xff);
  EXPECT_NE(k.warning.find("accessible by group or others (mode 0644)"), std::string::npos) << k.warning;
  EXPECT_NE(k.warning.find("chmod 600 " + k256), std::string::npos) << k.warning;

  auto error_of = [](const std::string& path) {
    try {
      read_key_file(path);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string expected = "expected one key of 32 or 64 hex digits (128 or 256 bits)";
  std::string e = error_of(write_file("key_char", "00010203040506070809za0b0c0d0e0f\n", 0600));
  EXPECT_NE(e.find("key_char:1:21: error: can-key: 'z' is not a hex digit"), std::string::npos) << e;
  EXPECT_NE(e.find(expected), std::string::npos) << e;
  e = error_of(write_file("key_short", "# c\n0001020304\n", 0600));
  EXPECT_NE(e.find("key_short:2:1: error: can-key: 10 hex digits"), std::string::npos) << e;
  e = error_of(write_file("key_two", std::string(kKeyHex) + "\n" + kOtherHex + "\n", 0600));
  EXPECT_NE(e.find("key_two:2:1: error: can-key: a second key (the first is on line 1)"), std::string::npos) << e;
  e = error_of(write_file("key_empty", "# nothing\n", 0600));
  EXPECT_NE(e.find("key_empty: error: can-key: no key in the file"), std::string::npos) << e;
  e = error_of(testing::TempDir() + "/no_such_key");
  EXPECT_NE(e.find("no_such_key: error: can-key: cannot read the file (No such file or directory)"), std::string::npos)
      << e;
}

// The truncated MAC is OpenSSL's CMAC of the documented input, for consecutive frames (the
// restarted context), and for 128- and 256-bit keys.
TEST(CanAuth, MacIsCmacOfIdLengthPayloadAndFreshness) {
  for (const std::string& hex : {std::string(kKeyHex), std::string(kKeyHex) + kOtherHex}) {
    const CanKey k = key(hex.c_str());
    Authenticator a(k);
    EXPECT_STREQ(a.algorithm(), k.size == 32 ? "CMAC-AES-256" : "CMAC-AES-128");
    for (int i = 0; i < 5; ++i) {
      std::uint8_t data[64];
      for (int j = 0; j < 64; ++j) data[j] = static_cast<std::uint8_t>(i * 31 + j);
      std::uint8_t got[16];
      const int len = 8 + 8 * i;
      a.mac(0x100 + i, len, data, 0x123456789abcull + i, got, 16);
      const std::vector<std::uint8_t> want = reference_cmac(k, 0x100 + i, len, data, 0x123456789abcull + i);
      EXPECT_EQ(0, std::memcmp(got, want.data(), 16)) << "frame " << i;
    }
  }
}

// A CAN FD command with freshness and MAC: accepted once; the same frame again is a replay;
// another key, or any bit flipped in the covered bytes, is a bad MAC; no room, missing.
TEST(CanAuth, InlineCommandWrongKeyFlippedBitReplay) {
  Authenticator tx(key(kKeyHex)), rx(key(kKeyHex)), other(key(kOtherHex));
  const std::uint64_t now = freshness_clock_us();
  canfd_frame f = fd_command(0x100, 48, 3);
  tx.protect_inline(f, 28, now);
  canfd_frame g = f;
  EXPECT_EQ(other.check_inline(f, 28, now), AuthVerdict::kBadMac);
  for (int bit = 0; bit < 40 * 8; ++bit) {
    canfd_frame x = f;
    x.data[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    ASSERT_EQ(rx.check_inline(x, 28, now), AuthVerdict::kBadMac) << "bit " << bit;
  }
  canfd_frame other_id = f;
  other_id.can_id = 0x110;
  EXPECT_EQ(rx.check_inline(other_id, 28, now), AuthVerdict::kBadMac);
  EXPECT_EQ(rx.check_inline(f, 28, now), AuthVerdict::kOk);
  EXPECT_EQ(rx.check_inline(g, 28, now + 10), AuthVerdict::kReplay);  // the genuine frame again
  // the next genuine frame is fresh; an older one captured before it is a replay
  canfd_frame h1 = fd_command(0x100, 48, 4), h2 = fd_command(0x100, 48, 5);
  tx.protect_inline(h1, 28, now + 100);
  tx.protect_inline(h2, 28, now + 200);
  EXPECT_EQ(rx.check_inline(h2, 28, now + 200), AuthVerdict::kOk);
  EXPECT_EQ(rx.check_inline(h1, 28, now + 200), AuthVerdict::kReplay);
  // too short for freshness and MAC
  EXPECT_EQ(rx.check_inline(fd_command(0x100, 32, 0), 28, now), AuthVerdict::kMissing);
  EXPECT_EQ(rx.last_accepted(0x100), tx.next_freshness(0x100, 0) - 1);
}

// A SESSION frame and its AUTH companion.
TEST(CanAuth, CompanionFrames) {
  Authenticator tx(key(kKeyHex)), rx(key(kKeyHex)), other(key(kOtherHex));
  const std::uint64_t now = freshness_clock_us();
  const canfd_frame stop = session_frame(SessionMsg::Kind::kStop, 0x1234);
  canfd_frame auth;
  tx.protect_companion(stop, id::kSessionAuth, auth, now);
  EXPECT_EQ(auth.can_id, id::kSessionAuth);
  EXPECT_EQ(auth.len, 8);
  EXPECT_EQ(static_cast<std::uint32_t>(auth.data[0] | auth.data[1] << 8 | auth.data[2] << 16 |
                                       static_cast<std::uint32_t>(auth.data[3]) << 24),
            static_cast<std::uint32_t>(now));  // the first value is the clock
  EXPECT_EQ(other.check_companion(stop, auth, now), AuthVerdict::kBadMac);
  // the companion of one frame does not authenticate another
  EXPECT_EQ(rx.check_companion(session_frame(SessionMsg::Kind::kStop, 0x1235), auth, now), AuthVerdict::kBadMac);
  EXPECT_EQ(rx.check_companion(session_frame(SessionMsg::Kind::kAlive, 0x1234), auth, now), AuthVerdict::kBadMac);
  for (int bit = 0; bit < 64; ++bit) {
    canfd_frame x = auth;
    x.data[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    ASSERT_EQ(rx.check_companion(stop, x, now), AuthVerdict::kBadMac) << "bit " << bit;
  }
  EXPECT_EQ(rx.check_companion(stop, auth, now), AuthVerdict::kOk);
  EXPECT_EQ(rx.check_companion(stop, auth, now + 1000), AuthVerdict::kReplay);
  // a frame authenticated long ago (outside the 5 s window) is refused even as the first
  Authenticator late(key(kKeyHex));
  EXPECT_EQ(late.check_companion(stop, auth, now + 6'000'000), AuthVerdict::kReplay);
  EXPECT_EQ(late.check_companion(stop, auth, now + 4'000'000), AuthVerdict::kOk);
}

// The receiver rebuilds the full freshness value from its low 32 bits around its clock,
// also across the wrap of the low bits; the sender's counter never runs behind its clock
// and always moves on.
TEST(CanAuth, FreshnessWindowAndWrap) {
  EXPECT_EQ(reconstruct_freshness(0x00000005u, 0x1fffffff0ull), 0x200000005ull);
  EXPECT_EQ(reconstruct_freshness(0xfffffff0u, 0x200000005ull), 0x1fffffff0ull);
  EXPECT_EQ(reconstruct_freshness(0x12345678u, 0x712345678ull), 0x712345678ull);
  EXPECT_EQ(reconstruct_freshness(0x92345678u, 0x712345678ull), 0x692345678ull);  // 2^31 behind is behind
  Authenticator tx(key(kKeyHex)), rx(key(kKeyHex));
  EXPECT_EQ(tx.next_freshness(0x80, 1000), 1000u);
  EXPECT_EQ(tx.next_freshness(0x80, 1000), 1001u);
  EXPECT_EQ(tx.next_freshness(0x80, 900), 1002u);   // a clock stepping back does not
  EXPECT_EQ(tx.next_freshness(0x80, 5000), 5000u);  // it follows the clock forward
  EXPECT_EQ(tx.next_freshness(0x81, 900), 900u);    // per identifier
  // frames across the wrap of the low 32 bits of the freshness value
  const std::uint64_t wrap = 0x3'0000'0000ull;
  const canfd_frame alive = session_frame(SessionMsg::Kind::kAlive, 7);
  Authenticator s(key(kKeyHex)), r(key(kKeyHex));
  for (std::uint64_t t = wrap - 3; t < wrap + 3; ++t) {
    canfd_frame auth;
    s.protect_companion(alive, id::kSessionAuth, auth, t);
    EXPECT_EQ(r.check_companion(alive, auth, t + 50), AuthVerdict::kOk) << std::hex << t;
    EXPECT_EQ(r.last_accepted(id::kSession), t);
  }
}

// Protecting and checking frames allocates nothing (the tick path).
TEST(CanAuth, NoAllocationOnTheTickPath) {
  if (!dexphase::testing::AllocCounter::available()) GTEST_SKIP() << "AddressSanitizer owns malloc";
  Authenticator tx(key(kKeyHex)), rx(key(kKeyHex));
  canfd_frame f = fd_command(0x100, 48, 1), auth;
  const canfd_frame alive = session_frame(SessionMsg::Kind::kAlive, 7);
  std::uint64_t allocations = 0, ok = 0;
  {
    dexphase::testing::CountAllocations counter;
    for (int i = 0; i < 1000; ++i) {
      const std::uint64_t now = freshness_clock_us();
      tx.protect_inline(f, 28, now);
      ok += rx.check_inline(f, 28, now) == AuthVerdict::kOk;
      tx.protect_companion(alive, id::kSessionAuth, auth, now);
      ok += rx.check_companion(alive, auth, now) == AuthVerdict::kOk;
      ok += rx.check_companion(alive, auth, now) == AuthVerdict::kReplay;
    }
    allocations = counter.count();
  }
  EXPECT_EQ(ok, 3000u);
  EXPECT_EQ(allocations, 0u);
}

}  // namespace
