// Certificates for TLS tests, made with openssl (Debian's) in a folder of
// the test: a CA, a server certificate for 127.0.0.1 and localhost, a
// client certificate of that CA, and a client certificate of another CA.
//
//   TestCertificates certs;
//   const std::string error = MakeTestCertificates(dir, certs);
//   ASSERT_TRUE(error.empty()) << error;
#pragma once

#include <filesystem>
#include <string>

namespace placerec::testing {

struct TestCertificates {
  std::filesystem::path ca;           // the CA's certificate (PEM)
  std::filesystem::path server_cert;  // signed by the CA, for 127.0.0.1 and localhost
  std::filesystem::path server_key;
  std::filesystem::path client_cert;  // signed by the CA, for client authentication
  std::filesystem::path client_key;
  std::filesystem::path rogue_cert;   // signed by another CA
  std::filesystem::path rogue_key;
};

// Makes the certificates in `dir` and names them in `certs`. Empty when every
// openssl command succeeded, else the failing command and openssl's output.
std::string MakeTestCertificates(const std::filesystem::path& dir, TestCertificates& certs);

// A text file's whole content ("" when it cannot be read).
std::string ReadTextFile(const std::filesystem::path& path);

}  // namespace placerec::testing
