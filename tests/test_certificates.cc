#include "tests/test_certificates.h"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

namespace placerec::testing {
namespace {

namespace fs = std::filesystem;

// EC P-256 keys: quick to make, and what gRPC's TLS stack negotiates anyway.
std::string NewKeyAndRequest(const std::string& name, const std::string& subject) {
  return "openssl req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -keyout " + name + ".key -out " + name +
         ".csr -subj " + subject;
}

std::string SignedBy(const std::string& ca, const std::string& name, const std::string& extensions_file,
                     int serial) {
  return "openssl x509 -req -in " + name + ".csr -CA " + ca + ".pem -CAkey " + ca + ".key -set_serial " +
         std::to_string(serial) + " -days 2 -out " + name + ".pem -extfile " + extensions_file;
}

std::string SelfSignedCa(const std::string& name, const std::string& subject) {
  return "openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -keyout " + name +
         ".key -out " + name + ".pem -days 2 -subj " + subject;
}

}  // namespace

std::string ReadTextFile(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string MakeTestCertificates(const fs::path& dir, TestCertificates& certs) {
  std::ofstream(dir / "server.ext") << "subjectAltName=IP:127.0.0.1,DNS:localhost\nextendedKeyUsage=serverAuth\n";
  std::ofstream(dir / "client.ext") << "extendedKeyUsage=clientAuth\n";
  const std::vector<std::string> commands = {
      SelfSignedCa("ca", "/CN=placerec-test-ca"),
      NewKeyAndRequest("server", "/CN=localhost"),
      SignedBy("ca", "server", "server.ext", 1),
      NewKeyAndRequest("client", "/CN=robot-alpha"),
      SignedBy("ca", "client", "client.ext", 2),
      SelfSignedCa("rogue-ca", "/CN=another-ca"),
      NewKeyAndRequest("rogue", "/CN=robot-alpha"),
      SignedBy("rogue-ca", "rogue", "client.ext", 3),
  };
  for (const std::string& command : commands) {
    const std::string line = "cd '" + dir.string() + "' && " + command + " >>openssl.log 2>&1";
    if (std::system(line.c_str()) != 0) return command + "\n" + ReadTextFile(dir / "openssl.log");
  }
  certs = {dir / "ca.pem",     dir / "server.pem", dir / "server.key", dir / "client.pem",
           dir / "client.key", dir / "rogue.pem",  dir / "rogue.key"};
  return {};
}

}  // namespace placerec::testing
