// The CLI and placerec-load over TLS and mutual TLS: a real placerec-server
// on 127.0.0.1 with certificates made by openssl for this test, called with
// --ca, --cert and --key. What a client with the right certificates can do,
// and the one clear line a client without them gets.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/clients/cli_runner.h"
#include "tests/clients/json_lines.h"
#include "tests/server_process.h"
#include "tests/test_certificates.h"
#include "tests/test_data.h"

namespace placerec::testing {
namespace {

namespace fs = std::filesystem;

class CliTlsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string error = MakeTestCertificates(dir_.path(), certs_);
    ASSERT_TRUE(error.empty()) << "openssl failed:\n" << error;
    ASSERT_TRUE(server_.Start({"--db", (dir_.path() / "tls.db").string(), "--tls-cert", certs_.server_cert.string(),
                               "--tls-key", certs_.server_key.string(), "--tls-client-ca", certs_.ca.string()}))
        << server_.log();
  }

  // The connection flags of a client holding the CA and the given certificate.
  std::vector<std::string> Mutual(const fs::path& cert, const fs::path& key) const {
    return {"--server", server_.address(), "--ca", certs_.ca.string(), "--cert", cert.string(), "--key", key.string()};
  }

  static std::vector<std::string> Join(std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  }

  ScratchDir dir_;
  TestCertificates certs_;
  ServerProcess server_;
};

TEST_F(CliTlsTest, TheClientsWorkOverMutualTls) {
  PLACEREC_REQUIRE_DATA();
  const auto client = Mutual(certs_.client_cert, certs_.client_key);
  const std::string frame = StrechaImages("strecha-768/castle-P30").front();

  const CliResult submitted = RunCli("placerec", Join({"submit", "--robot", "alpha", "--json", frame}, client));
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err << server_.log();
  const std::vector<Struct> lines = JsonLines(submitted.out);
  ASSERT_EQ(lines.size(), 1u) << submitted.out;
  EXPECT_GE(Number(lines[0], "scene_id"), 1);

  const CliResult stats = RunCli("placerec", Join({"stats", "--json"}, client));
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  EXPECT_EQ(Number(JsonObject(stats.out), "scenes"), 1);

  const CliResult query = RunCli("placerec", Join({"query", "--json", frame}, client));
  EXPECT_EQ(query.exit_code, 0) << query.err;

  const CliResult load =
      RunCli("placerec-load", Join({"--sequence", *DataRoot() + "/strecha-768/castle-P30/sequence.txt", "--robots",
                                    "1", "--frames", "2", "--json"},
                                   client));
  ASSERT_EQ(load.exit_code, 0) << load.err;
  EXPECT_EQ(Number(JsonObject(load.out), "accepted"), 2);
}

TEST_F(CliTlsTest, AClientWithoutTheRightCertificateGetsOneClearLine) {
  const std::vector<std::vector<std::string>> refused = {
      {"--server", server_.address()},                                // plaintext against TLS
      {"--server", server_.address(), "--ca", certs_.ca.string()},    // TLS without a client certificate
      Mutual(certs_.rogue_cert, certs_.rogue_key),                    // a certificate of another CA
  };
  for (const std::vector<std::string>& flags : refused) {
    const CliResult r = RunCli("placerec", Join({"stats", "--timeout", "5"}, flags));
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find("placerec: cannot reach server " + server_.address() + ": "), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  // A CA file that is not there is a usage error, before any connection.
  const CliResult missing =
      RunCli("placerec", {"stats", "--server", server_.address(), "--ca", (dir_.path() / "none.pem").string()});
  EXPECT_EQ(missing.exit_code, 2) << missing.err;
}

}  // namespace
}  // namespace placerec::testing
