// Bearer-token checks. Tokens are compared in constant time (SHA-256 of both
// sides, then CRYPTO_memcmp), so response timing leaks nothing about a token.
// An empty expected token means "this endpoint group is open" (only allowed on
// loopback; the server refuses other bindings without tokens).
#pragma once

#include <string>
#include <string_view>

namespace prism::server {

// The token of an "Authorization: Bearer <token>" header value; empty if absent or malformed.
std::string BearerToken(std::string_view authorization_header);

// The password of an "Authorization: Basic base64(user:password)" header value; empty if absent or malformed.
std::string BasicPassword(std::string_view authorization_header);

// Constant-time equality of two secrets of any length.
bool SecretsEqual(std::string_view a, std::string_view b);

// 127.0.0.0/8, ::1 or "localhost".
bool IsLoopbackHost(std::string_view host);

// Reads a token file: its first line, surrounding whitespace removed. Empty on error.
std::string ReadTokenFile(const std::string& path, std::string* error);

}  // namespace prism::server
