#include "storage/descriptor_space.h"

#include <utility>
#include <vector>

namespace placerec::storage {

struct DescriptorSpace::Statements {
  Statement best_fit;
  Statement insert;
  Statement erase;
  Statement before;
  Statement at;
};

DescriptorSpace::DescriptorSpace(std::unique_ptr<Statements> statements) : statements_(std::move(statements)) {}
DescriptorSpace::DescriptorSpace(DescriptorSpace&&) noexcept = default;
DescriptorSpace& DescriptorSpace::operator=(DescriptorSpace&&) noexcept = default;
DescriptorSpace::~DescriptorSpace() = default;

Result<DescriptorSpace> DescriptorSpace::Prepare(const Connection& connection) {
  const char* const sql[] = {
      "SELECT offset, bytes FROM descriptor_free WHERE bytes >= ?1 ORDER BY bytes, offset LIMIT 1",
      "INSERT INTO descriptor_free(offset, bytes) VALUES (?1, ?2)",
      "DELETE FROM descriptor_free WHERE offset = ?1",
      "SELECT offset, bytes FROM descriptor_free WHERE offset < ?1 ORDER BY offset DESC LIMIT 1",
      "SELECT bytes FROM descriptor_free WHERE offset = ?1",
  };
  Result<std::vector<Statement>> prepared = PrepareAll(connection, sql);
  if (!prepared.ok()) return prepared.status();
  std::vector<Statement>& s = *prepared;
  return DescriptorSpace(std::make_unique<Statements>(Statements{
      std::move(s[0]), std::move(s[1]), std::move(s[2]), std::move(s[3]), std::move(s[4])}));
}

Status DescriptorSpace::Insert(std::int64_t offset, std::int64_t bytes) {
  StatementUse insert(statements_->insert);
  return insert.Bind(1, offset).Bind(2, bytes).Run();
}

Status DescriptorSpace::Erase(std::int64_t offset) {
  StatementUse erase(statements_->erase);
  return erase.Bind(1, offset).Run();
}

Result<std::int64_t> DescriptorSpace::Place(std::span<const std::uint8_t> rows, DescriptorFile& file) {
  if (rows.empty()) return file.Append(rows);
  const auto size = static_cast<std::int64_t>(rows.size());
  std::int64_t offset = 0;
  std::int64_t bytes = 0;
  {
    StatementUse fit(statements_->best_fit);
    Result<bool> row = fit.Bind(1, size).Step();
    if (!row.ok()) return row.status();
    if (!*row) return file.Append(rows);
    offset = fit.Int64(0);
    bytes = fit.Int64(1);
  }
  if (Status s = Erase(offset); !s.ok()) return s;
  if (bytes > size) {
    if (Status s = Insert(offset + size, bytes - size); !s.ok()) return s;
  }
  if (Status s = file.WriteAt(offset, rows); !s.ok()) return s;
  return offset;
}

Status DescriptorSpace::Free(std::int64_t offset, std::int64_t bytes) {
  if (bytes <= 0) return Status::Ok();
  std::int64_t after_bytes = 0;  // a free extent starting where this one ends
  {
    StatementUse after(statements_->at);
    Result<bool> row = after.Bind(1, offset + bytes).Step();
    if (!row.ok()) return row.status();
    if (*row) after_bytes = after.Int64(0);
  }
  if (after_bytes > 0) {
    if (Status s = Erase(offset + bytes); !s.ok()) return s;
    bytes += after_bytes;
  }
  std::int64_t before_offset = 0;  // a free extent ending where this one starts
  std::int64_t before_bytes = 0;
  {
    StatementUse before(statements_->before);
    Result<bool> row = before.Bind(1, offset).Step();
    if (!row.ok()) return row.status();
    if (*row && before.Int64(0) + before.Int64(1) == offset) {
      before_offset = before.Int64(0);
      before_bytes = before.Int64(1);
    }
  }
  if (before_bytes > 0) {
    if (Status s = Erase(before_offset); !s.ok()) return s;
    offset = before_offset;
    bytes += before_bytes;
  }
  return Insert(offset, bytes);
}

}  // namespace placerec::storage
