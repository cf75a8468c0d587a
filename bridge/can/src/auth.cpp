#include "dexphase/bridge/can/auth.hpp"

#include <openssl/core_names.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/params.h>
#include <sys/stat.h>
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace dexphase::bridge::can {
namespace {

constexpr const char* kExpected = "expected one key of 32 or 64 hex digits (128 or 256 bits) on one line";

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

[[noreturn]] void key_error(const std::string& name, int line, int col, const std::string& what) {
  std::string where = name;
  if (line > 0) where += ":" + std::to_string(line) + ":" + std::to_string(col);
  throw std::runtime_error(where + ": error: can-key: " + what + "; " + kExpected);
}

void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_u64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t get_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

}  // namespace

CanKey parse_key_text(const std::string& text, const std::string& name) {
  CanKey key;
  std::istringstream in(text);
  std::string line;
  int number = 0, found_line = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    if (found_line) key_error(name, number, static_cast<int>(first) + 1, "a second key (the first is on line " +
                                                                            std::to_string(found_line) + ")");
    found_line = number;
    const std::size_t last = line.find_last_not_of(" \t");
    std::string hex = line.substr(first, last - first + 1);
    for (std::size_t i = 0; i < hex.size(); ++i)
      if (hex_value(hex[i]) < 0)
        key_error(name, number, static_cast<int>(first + i) + 1,
                  std::string("'") + hex[i] + "' is not a hex digit");
    if (hex.size() != 32 && hex.size() != 64)
      key_error(name, number, static_cast<int>(first) + 1, std::to_string(hex.size()) + " hex digits");
    key.size = static_cast<int>(hex.size() / 2);
    for (int i = 0; i < key.size; ++i)
      key.bytes[static_cast<std::size_t>(i)] =
          static_cast<std::uint8_t>(hex_value(hex[2 * static_cast<std::size_t>(i)]) << 4 |
                                    hex_value(hex[2 * static_cast<std::size_t>(i) + 1]));
  }
  if (!found_line) key_error(name, 0, 0, "no key in the file");
  return key;
}

KeyFile read_key_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) key_error(path, 0, 0, std::string("cannot read the file (") + std::strerror(errno) + ")");
  std::stringstream ss;
  ss << in.rdbuf();
  KeyFile k;
  k.key = parse_key_text(ss.str(), path);
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && (st.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    char mode[16];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    k.warning = "the CAN key file " + path + " is accessible by group or others (mode " + mode +
                "): keep it private (chmod 600 " + path + ")";
  }
  return k;
}

std::uint64_t freshness_clock_us() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000u + static_cast<std::uint64_t>(ts.tv_nsec) / 1000u;
}

std::uint64_t reconstruct_freshness(std::uint32_t low32, std::uint64_t reference) {
  // the candidate with these low bits in the 2^32-wide window centred on the reference
  const std::uint64_t base = reference - 0x80000000ull;
  return base + static_cast<std::uint32_t>(low32 - static_cast<std::uint32_t>(base));
}

const char* to_string(AuthVerdict v) {
  switch (v) {
    case AuthVerdict::kOk: return "ok";
    case AuthVerdict::kBadMac: return "bad MAC";
    case AuthVerdict::kReplay: return "replay";
    case AuthVerdict::kMissing: return "missing MAC";
  }
  return "?";
}

void AuthCounters::count(AuthVerdict v) {
  switch (v) {
    case AuthVerdict::kOk: ++ok; break;
    case AuthVerdict::kBadMac: ++bad_mac; break;
    case AuthVerdict::kReplay: ++replay; break;
    case AuthVerdict::kMissing: ++missing; break;
  }
}

Authenticator::Authenticator(const CanKey& key, std::chrono::nanoseconds window)
    : key_size_(key.size),
      window_us_(static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(window).count())),
      sent_(CAN_SFF_MASK + 1, 0),
      accepted_(CAN_SFF_MASK + 1, 0) {
  if (key.size != 16 && key.size != 32) throw std::invalid_argument("CAN authentication: the key must be 128 or 256 bits");
  mac_ = EVP_MAC_fetch(nullptr, "CMAC", nullptr);
  if (mac_) ctx_ = EVP_MAC_CTX_new(mac_);
  char cipher[16];
  std::snprintf(cipher, sizeof cipher, "%s", key.size == 32 ? "AES-256-CBC" : "AES-128-CBC");
  const OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_CIPHER, cipher, 0),
                               OSSL_PARAM_construct_end()};
  if (!ctx_ || EVP_MAC_init(ctx_, key.bytes.data(), static_cast<std::size_t>(key.size), params) != 1) {
    EVP_MAC_CTX_free(ctx_);
    EVP_MAC_free(mac_);
    throw std::runtime_error("CAN authentication: OpenSSL cannot set up CMAC with AES (EVP_MAC_init failed)");
  }
  // one MAC now: whatever OpenSSL sets up lazily happens here, not on the tick path
  std::uint8_t warm[8] = {}, out[16];
  mac(0, 8, warm, 0, out, 16);
}

Authenticator::~Authenticator() {
  EVP_MAC_CTX_free(ctx_);
  EVP_MAC_free(mac_);
}

void Authenticator::mac(std::uint32_t can_id, int len, const std::uint8_t* data, std::uint64_t freshness,
                        std::uint8_t* out, int out_len) {
  // (id u32, len u8, data, freshness u64), little-endian
  std::uint8_t buf[4 + 1 + CANFD_MAX_DLEN + 8];
  len = std::clamp(len, 0, CANFD_MAX_DLEN);
  put_u32(buf, can_id & CAN_SFF_MASK);
  buf[4] = static_cast<std::uint8_t>(len);
  std::memcpy(buf + 5, data, static_cast<std::size_t>(len));
  put_u64(buf + 5 + len, freshness);
  std::uint8_t full[16];
  std::size_t n = 0;
  // a NULL key restarts the keyed context (no allocation)
  if (EVP_MAC_init(ctx_, nullptr, 0, nullptr) != 1 ||
      EVP_MAC_update(ctx_, buf, static_cast<std::size_t>(5 + len + 8)) != 1 ||
      EVP_MAC_final(ctx_, full, &n, sizeof full) != 1 || n != sizeof full) {
    // never expected; a MAC of zeros fails every verification rather than passing one
    std::memset(full, 0, sizeof full);
  }
  std::memcpy(out, full, static_cast<std::size_t>(std::clamp(out_len, 0, 16)));
}

std::uint64_t Authenticator::next_freshness(std::uint32_t can_id, std::uint64_t now_us) {
  std::uint64_t& s = sent_[can_id & CAN_SFF_MASK];
  s = std::max(s + 1, now_us);
  return s;
}

void Authenticator::protect_companion(const canfd_frame& parent, std::uint32_t auth_id, canfd_frame& auth,
                                      std::uint64_t now_us) {
  const std::uint64_t fv = next_freshness(parent.can_id, now_us);
  std::memset(&auth, 0, sizeof auth);
  auth.can_id = auth_id;
  auth.len = 8;
  put_u32(auth.data, static_cast<std::uint32_t>(fv));
  mac(parent.can_id, parent.len, parent.data, fv, auth.data + kCompanionFreshnessBytes, kCompanionMacBytes);
}

void Authenticator::protect_inline(canfd_frame& f, int at, std::uint64_t now_us) {
  const std::uint64_t fv = next_freshness(f.can_id, now_us);
  put_u32(f.data + at, static_cast<std::uint32_t>(fv));
  mac(f.can_id, at + kFdFreshnessBytes, f.data, fv, f.data + at + kFdFreshnessBytes, kFdMacBytes);
}

bool Authenticator::companion_mac_ok(const canfd_frame& parent, const canfd_frame& auth, std::uint64_t now_us) {
  if (auth.len != 8) return false;
  const std::uint64_t fv = reconstruct_freshness(get_u32(auth.data), now_us);
  std::uint8_t want[kCompanionMacBytes];
  mac(parent.can_id, parent.len, parent.data, fv, want, kCompanionMacBytes);
  return CRYPTO_memcmp(want, auth.data + kCompanionFreshnessBytes, kCompanionMacBytes) == 0;
}

AuthVerdict Authenticator::accept(std::uint32_t can_id, std::uint64_t fv, std::uint64_t now_us) {
  std::uint64_t& last = accepted_[can_id & CAN_SFF_MASK];
  if (fv <= last) return AuthVerdict::kReplay;
  if (fv + window_us_ < now_us || fv > now_us + window_us_) return AuthVerdict::kReplay;
  last = fv;
  return AuthVerdict::kOk;
}

AuthVerdict Authenticator::accept_companion(const canfd_frame& parent, const canfd_frame& auth, std::uint64_t now_us) {
  return accept(parent.can_id, reconstruct_freshness(get_u32(auth.data), now_us), now_us);
}

AuthVerdict Authenticator::check_companion(const canfd_frame& parent, const canfd_frame& auth, std::uint64_t now_us) {
  if (!companion_mac_ok(parent, auth, now_us)) return AuthVerdict::kBadMac;
  return accept(parent.can_id, reconstruct_freshness(get_u32(auth.data), now_us), now_us);
}

AuthVerdict Authenticator::check_inline(const canfd_frame& f, int at, std::uint64_t now_us) {
  if (at < 0 || at + kFdAuthBytes > f.len) return AuthVerdict::kMissing;
  const std::uint64_t fv = reconstruct_freshness(get_u32(f.data + at), now_us);
  std::uint8_t want[kFdMacBytes];
  mac(f.can_id, at + kFdFreshnessBytes, f.data, fv, want, kFdMacBytes);
  if (CRYPTO_memcmp(want, f.data + at + kFdFreshnessBytes, kFdMacBytes) != 0) return AuthVerdict::kBadMac;
  return accept(f.can_id, fv, now_us);
}

}  // namespace dexphase::bridge::can
