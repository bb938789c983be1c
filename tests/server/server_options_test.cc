// The two tiers' options (server/server_options.h): what each role refuses.
#include <gtest/gtest.h>

#include <fstream>

#include "server/server_options.h"
#include "tests/server/server_test_support.h"

namespace placerec::testing {
namespace {

Result<server::ServerOptions> Parse(std::vector<std::string> args) {
  args.insert(args.begin(), "placerec-server");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return server::ParseServerOptions(static_cast<int>(argv.size()), argv.data());
}

class ServerOptionsTest : public ::testing::Test {
 protected:
  void SetUp() override { std::ofstream(pem_) << "-----BEGIN CERTIFICATE-----\n"; }
  TempDir dir_;
  const std::string pem_ = (dir_.path() / "any.pem").string();
};

TEST_F(ServerOptionsTest, TheRolesAndThePoolAreParsed) {
  const Result<server::ServerOptions> extractor = Parse({"--role", "extractor", "--insecure"});
  ASSERT_TRUE(extractor.ok()) << extractor.status().ToString();
  EXPECT_EQ(extractor->role, server::ServerRole::kExtractor);
  const Result<server::ServerOptions> index =
      Parse({"--insecure", "--extractors", "ipv4:127.0.0.1:7001,127.0.0.1:7002", "--extractor-attempts", "5"});
  ASSERT_TRUE(index.ok()) << index.status().ToString();
  EXPECT_EQ(index->role, server::ServerRole::kIndex);
  EXPECT_EQ(index->extractors.target, "ipv4:127.0.0.1:7001,127.0.0.1:7002");
  EXPECT_TRUE(index->extractors.insecure);
  const Result<server::ServerOptions> tls = Parse({"--tls-cert", pem_, "--tls-key", pem_, "--extractors", "dns:///e:1",
                                                   "--extractor-ca", pem_, "--extractor-cert", pem_, "--extractor-key",
                                                   pem_});
  EXPECT_TRUE(tls.ok()) << tls.status().ToString();
}

TEST_F(ServerOptionsTest, EachRoleRefusesWhatItHasNoUseFor) {
  const std::vector<std::vector<std::string>> refused = {
      {"--role", "librarian", "--insecure"},
      {"--role", "extractor", "--insecure", "--extractors", "ipv4:127.0.0.1:7001"},
      {"--role", "extractor", "--insecure", "--tokens", pem_},
      {"--role", "extractor", "--insecure", "--http-listen", "8080"},
      {"--tls-cert", pem_, "--tls-key", pem_, "--extractors", "dns:///e:1"},  // plaintext to the pool not asked for
      {"--insecure", "--extractors", "dns:///e:1", "--extractor-ca", pem_, "--extractor-cert", pem_},
      {"--insecure", "--extractors", "dns:///e:1", "--extractor-cert", pem_, "--extractor-key", pem_},
      {"--insecure", "--extractors", "dns:///e:1", "--extractor-attempts", "0"},
      {"--insecure", "--extractors", "dns:///e:1", "--extractor-attempts", "6"},
      {"--insecure", "--extractors", "dns:///e:1", "--extractor-timeout", "0"},
  };
  for (const std::vector<std::string>& args : refused) {
    const Result<server::ServerOptions> options = Parse(args);
    EXPECT_EQ(options.status().code(), StatusCode::kInvalidArgument) << args[1] << " " << args.back();
    EXPECT_FALSE(options.status().message().empty());
  }
}

}  // namespace
}  // namespace placerec::testing
