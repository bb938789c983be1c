// RAII over the SQLite C API: a connection, a prepared statement, one use of
// a statement (bound parameters, reset on scope exit), a transaction
// (rolled back unless committed) and a savepoint. storage/ is the only
// module that includes sqlite3.h.
//
//   Result<Connection> db = Connection::Open(path, OpenMode::kReadWriteCreate);
//   Result<Statement> insert = Statement::Prepare(*db, "INSERT INTO t(a, b) VALUES (?1, ?2)");
//   Result<Transaction> txn = Transaction::Begin(*db, TransactionKind::kImmediate);
//   {
//     StatementUse use(*insert);
//     if (Status s = use.Bind(1, 42).Bind(2, "x").Run(); !s.ok()) return s;
//   }                                   // reset and bindings cleared here
//   return txn->Commit();               // else the destructor rolls back
//
// Thread-compatible: a connection and its statements are used by one
// thread at a time (the writer thread, or the holder of a pool lease).
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"

namespace placerec::storage {

// The Status for an SQLite result code, with what was being done and
// SQLite's own message (read from `db` at once, before another call
// overwrites it). Codes: constraint -> ALREADY_EXISTS (primary key, unique)
// or INVALID_ARGUMENT; full disk or file size limit -> RESOURCE_EXHAUSTED;
// busy -> UNAVAILABLE; corrupt -> DATA_LOSS; not a database -> FAILED_PRECONDITION.
Status SqliteStatus(sqlite3* db, int rc, std::string_view context);

enum class OpenMode {
  kReadOnly,         // never writes the main file (the -shm of a WAL database excepted)
  kReadWriteCreate,  // creates the file when absent
};

enum class TransactionKind {
  kDeferred,   // a read snapshot (WAL: sees one committed state throughout)
  kImmediate,  // takes the write lock at BEGIN, so a write never fails half-way on a busy lock
};

class Statement;

class Connection {
 public:
  // Opens `path` (a filesystem path, never a URI) with extended result codes.
  static Result<Connection> Open(const std::string& path, OpenMode mode, int busy_timeout_ms);

  Connection(Connection&&) noexcept;
  Connection& operator=(Connection&&) noexcept;
  ~Connection();

  sqlite3* get() const { return db_.get(); }
  const std::string& path() const { return path_; }

  // Runs constant SQL text with no parameters (pragmas, DDL).
  Status Exec(const char* sql);
  // The integer of a one-row, one-column query ("PRAGMA user_version").
  Result<std::int64_t> QueryInt(const char* sql);
  // The text of a one-row, one-column query ("PRAGMA journal_mode = WAL").
  Result<std::string> QueryText(const char* sql);
  // False once SQLite has rolled a transaction back by itself (it may after
  // SQLITE_FULL or an I/O error) or when none is open.
  bool InTransaction() const;

 private:
  friend class Transaction;
  friend class Savepoint;
  struct Closer {
    void operator()(sqlite3* db) const;
  };
  struct Control;  // BEGIN / COMMIT / ROLLBACK / SAVEPOINT statements, prepared once

  Connection(std::unique_ptr<sqlite3, Closer> db, std::string path);

  std::unique_ptr<sqlite3, Closer> db_;
  std::unique_ptr<Control> control_;  // declared after db_: finalised before the close
  std::string path_;
};

// A prepared statement, prepared once and reused through StatementUse.
class Statement {
 public:
  static Result<Statement> Prepare(const Connection& connection, const char* sql);
  sqlite3_stmt* get() const { return stmt_.get(); }

 private:
  struct Finalizer {
    void operator()(sqlite3_stmt* stmt) const { sqlite3_finalize(stmt); }
  };
  explicit Statement(sqlite3_stmt* stmt) : stmt_(stmt) {}
  std::unique_ptr<sqlite3_stmt, Finalizer> stmt_;
};

// Prepares each SQL text in order; the first failure is returned.
Result<std::vector<Statement>> PrepareAll(const Connection& connection, std::span<const char* const> sql);

// One execution of a prepared statement. Bind errors are kept and returned
// by the first Step/Run. Resets the statement and clears its bindings on
// scope exit, so a statement never stays active (holding a read snapshot)
// after its use. Blobs and text are bound without a copy: they must outlive
// the use.
class StatementUse {
 public:
  explicit StatementUse(Statement& statement);
  ~StatementUse();
  StatementUse(const StatementUse&) = delete;
  StatementUse& operator=(const StatementUse&) = delete;

  StatementUse& Bind(int index, std::int64_t value);
  StatementUse& Bind(int index, int value) { return Bind(index, static_cast<std::int64_t>(value)); }
  StatementUse& Bind(int index, double value);
  StatementUse& Bind(int index, std::string_view text);
  StatementUse& BindBlob(int index, std::span<const std::uint8_t> bytes);  // empty -> a zero-length blob
  StatementUse& BindNull(int index);

  // true: a row is ready; false: done.
  Result<bool> Step();
  // Steps to the end; an error if the statement returns a row.
  Status Run();

  std::int64_t Int64(int column) const { return sqlite3_column_int64(stmt_, column); }
  int Int(int column) const { return sqlite3_column_int(stmt_, column); }
  double Double(int column) const { return sqlite3_column_double(stmt_, column); }
  bool IsNull(int column) const { return sqlite3_column_type(stmt_, column) == SQLITE_NULL; }
  std::string_view Text(int column) const;
  // Valid until the next Step or the end of the use.
  std::span<const std::uint8_t> Blob(int column) const;

  // Rows changed by this INSERT/UPDATE once run; the row id it inserted.
  int Changes() const { return sqlite3_changes(sqlite3_db_handle(stmt_)); }
  std::int64_t LastInsertRowId() const { return sqlite3_last_insert_rowid(sqlite3_db_handle(stmt_)); }

 private:
  void Keep(int rc, int index);

  sqlite3_stmt* stmt_;
  Status bind_status_;
};

// A transaction: BEGIN at Begin, ROLLBACK in the destructor unless Commit
// succeeded (nothing when SQLite already rolled it back by itself).
class Transaction {
 public:
  static Result<Transaction> Begin(Connection& connection, TransactionKind kind);
  Transaction(Transaction&& other) noexcept;
  Transaction& operator=(Transaction&&) = delete;
  ~Transaction();

  Status Commit();

 private:
  explicit Transaction(Connection* connection) : connection_(connection) {}
  Connection* connection_;  // not owned; null once committed or moved from
};

// A savepoint inside a transaction: one frame of a group commit. Rolled
// back to (and released) in the destructor unless Release succeeded.
class Savepoint {
 public:
  static Result<Savepoint> Begin(Connection& connection);
  Savepoint(Savepoint&& other) noexcept;
  Savepoint& operator=(Savepoint&&) = delete;
  ~Savepoint();

  Status Release();

 private:
  explicit Savepoint(Connection* connection) : connection_(connection) {}
  Connection* connection_;  // not owned; null once released or moved from
};

}  // namespace placerec::storage
