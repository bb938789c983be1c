#include "storage/sqlite_handle.h"

#include <cerrno>
#include <cstring>
#include <utility>

#include "storage/no_room.h"

namespace placerec::storage {
namespace {

std::string Describe(sqlite3* db, int rc, std::string_view context) {
  std::string message(context);
  message += ": ";
  message += db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  message += " (";
  message += sqlite3_errstr(rc);
  message += ", code " + std::to_string(rc) + ")";
  return message;
}

int LastErrnoOf(sqlite3_file* file) {
  int err = 0;
  if (file == nullptr || file->pMethods == nullptr) return 0;
  return file->pMethods->xFileControl(file, SQLITE_FCNTL_LAST_ERRNO, &err) == SQLITE_OK ? err : 0;
}

// The errno behind an I/O error. sqlite3_system_errno reads errno after
// SQLite's own clean-up calls, which may have overwritten it; the file that
// failed keeps its own: the WAL for a transaction's writes (every write
// goes there in WAL mode), the main file for a checkpoint's.
int IoErrno(sqlite3* db) {
  if (db == nullptr) return 0;
  if (const int err = sqlite3_system_errno(db); IsNoRoom(err)) return err;
  sqlite3_file* journal = nullptr;
  if (sqlite3_file_control(db, "main", SQLITE_FCNTL_JOURNAL_POINTER, &journal) == SQLITE_OK) {
    if (const int err = LastErrnoOf(journal); IsNoRoom(err)) return err;
  }
  int err = 0;
  if (sqlite3_file_control(db, "main", SQLITE_FCNTL_LAST_ERRNO, &err) == SQLITE_OK && IsNoRoom(err)) return err;
  return sqlite3_system_errno(db);
}

// SQLITE_FULL (ENOSPC), and the I/O errors that mean "no room": a quota,
// or the process's file size limit (write() fails with EFBIG, which SQLite
// reports as SQLITE_IOERR_WRITE).
Status NoRoom(sqlite3* db, int rc, int err, std::string_view context) {
  return NoRoomError(err, Describe(db, rc, context));
}

}  // namespace

Status SqliteStatus(sqlite3* db, int rc, std::string_view context) {
  const int primary = rc & 0xff;
  const int err = primary == SQLITE_IOERR ? IoErrno(db) : db != nullptr ? sqlite3_system_errno(db) : 0;
  switch (primary) {
    case SQLITE_OK:
    case SQLITE_ROW:
    case SQLITE_DONE:
      return Status::Ok();
    case SQLITE_CONSTRAINT:
      if (rc == SQLITE_CONSTRAINT_PRIMARYKEY || rc == SQLITE_CONSTRAINT_UNIQUE) {
        return Status(StatusCode::kAlreadyExists, Describe(db, rc, context));
      }
      return InvalidArgumentError(Describe(db, rc, context));
    case SQLITE_FULL:
      return NoRoom(db, rc, ENOSPC, context);
    case SQLITE_IOERR:
      if (IsNoRoom(err)) return NoRoom(db, rc, err, context);
      return Status(StatusCode::kUnavailable, "I/O error: " + Describe(db, rc, context));
    case SQLITE_NOMEM:
      return ResourceExhaustedError(Describe(db, rc, context));
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return Status(StatusCode::kUnavailable,
                    "the database is locked by another connection: " + Describe(db, rc, context));
    case SQLITE_CORRUPT:
      return Status(StatusCode::kDataLoss, "the database file is corrupt: " + Describe(db, rc, context));
    case SQLITE_NOTADB:
      return Status(StatusCode::kFailedPrecondition, "not an SQLite database: " + Describe(db, rc, context));
    case SQLITE_READONLY:
      return Status(StatusCode::kFailedPrecondition, "read-only: " + Describe(db, rc, context));
    case SQLITE_PERM:
    case SQLITE_AUTH:
      return Status(StatusCode::kPermissionDenied, Describe(db, rc, context));
    case SQLITE_CANTOPEN:
      if (err == EACCES || err == EPERM) return Status(StatusCode::kPermissionDenied, Describe(db, rc, context));
      if (err == ENOENT) return NotFoundError(Describe(db, rc, context));
      return Status(StatusCode::kUnavailable, Describe(db, rc, context));
    case SQLITE_TOOBIG:
    case SQLITE_MISMATCH:
      return InvalidArgumentError(Describe(db, rc, context));
    case SQLITE_INTERRUPT:
      return Status(StatusCode::kCancelled, Describe(db, rc, context));
    default:
      return InternalError(Describe(db, rc, context));
  }
}

// ---------------------------------------------------------------- Connection

struct Connection::Control {
  Statement begin_deferred;
  Statement begin_immediate;
  Statement commit;
  Statement rollback;
  Statement savepoint;
  Statement release;
  Statement rollback_to;
};

void Connection::Closer::operator()(sqlite3* db) const { sqlite3_close_v2(db); }

Connection::Connection(std::unique_ptr<sqlite3, Closer> db, std::string path)
    : db_(std::move(db)), path_(std::move(path)) {}
Connection::Connection(Connection&&) noexcept = default;
Connection& Connection::operator=(Connection&&) noexcept = default;
Connection::~Connection() = default;

Result<Connection> Connection::Open(const std::string& path, OpenMode mode, int busy_timeout_ms) {
  // SQLITE_OPEN_URI is left off: `path` is always a filesystem path. NOMUTEX:
  // the connection is used by one thread at a time (class comment).
  const int flags = SQLITE_OPEN_NOMUTEX | SQLITE_OPEN_EXRESCODE |
                    (mode == OpenMode::kReadOnly ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &raw, flags, nullptr);
  std::unique_ptr<sqlite3, Closer> db(raw);  // sqlite3_open_v2 may hand back a handle even on failure
  if (rc != SQLITE_OK) return SqliteStatus(db.get(), rc, "cannot open " + path);
  sqlite3_busy_timeout(db.get(), busy_timeout_ms);
  Connection connection(std::move(db), path);
  const auto prepare = [&](const char* sql) { return Statement::Prepare(connection, sql); };
  Result<Statement> begin_deferred = prepare("BEGIN DEFERRED");
  Result<Statement> begin_immediate = prepare("BEGIN IMMEDIATE");
  Result<Statement> commit = prepare("COMMIT");
  Result<Statement> rollback = prepare("ROLLBACK");
  Result<Statement> savepoint = prepare("SAVEPOINT frame");
  Result<Statement> release = prepare("RELEASE frame");
  Result<Statement> rollback_to = prepare("ROLLBACK TO frame");
  for (const Result<Statement>* s : {&begin_deferred, &begin_immediate, &commit, &rollback, &savepoint, &release,
                                     &rollback_to}) {
    if (!s->ok()) return s->status();
  }
  connection.control_ = std::make_unique<Control>(Control{
      std::move(*begin_deferred), std::move(*begin_immediate), std::move(*commit), std::move(*rollback),
      std::move(*savepoint), std::move(*release), std::move(*rollback_to)});
  return connection;
}

Status Connection::Exec(const char* sql) {
  const int rc = sqlite3_exec(db_.get(), sql, nullptr, nullptr, nullptr);
  return SqliteStatus(db_.get(), rc, sql);
}

Result<std::int64_t> Connection::QueryInt(const char* sql) {
  Result<Statement> statement = Statement::Prepare(*this, sql);
  if (!statement.ok()) return statement.status();
  StatementUse use(*statement);
  Result<bool> row = use.Step();
  if (!row.ok()) return row.status();
  if (!*row) return InternalError(std::string(sql) + ": returned no row");
  return use.Int64(0);
}

Result<std::string> Connection::QueryText(const char* sql) {
  Result<Statement> statement = Statement::Prepare(*this, sql);
  if (!statement.ok()) return statement.status();
  StatementUse use(*statement);
  Result<bool> row = use.Step();
  if (!row.ok()) return row.status();
  if (!*row) return InternalError(std::string(sql) + ": returned no row");
  return std::string(use.Text(0));
}

bool Connection::InTransaction() const { return sqlite3_get_autocommit(db_.get()) == 0; }

// ---------------------------------------------------------------- Statement

Result<Statement> Statement::Prepare(const Connection& connection, const char* sql) {
  sqlite3_stmt* stmt = nullptr;
  const int rc = sqlite3_prepare_v3(connection.get(), sql, -1, SQLITE_PREPARE_PERSISTENT, &stmt, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(stmt);
    return SqliteStatus(connection.get(), rc, std::string("cannot prepare \"") + sql + "\"");
  }
  return Statement(stmt);
}

Result<std::vector<Statement>> PrepareAll(const Connection& connection, std::span<const char* const> sql) {
  std::vector<Statement> prepared;
  prepared.reserve(sql.size());
  for (const char* text : sql) {
    Result<Statement> statement = Statement::Prepare(connection, text);
    if (!statement.ok()) return statement.status();
    prepared.push_back(std::move(*statement));
  }
  return prepared;
}

StatementUse::StatementUse(Statement& statement) : stmt_(statement.get()) {}

StatementUse::~StatementUse() {
  sqlite3_reset(stmt_);  // returns the last step's error again: already reported
  sqlite3_clear_bindings(stmt_);
}

void StatementUse::Keep(int rc, int index) {
  if (rc == SQLITE_OK || !bind_status_.ok()) return;
  bind_status_ = SqliteStatus(sqlite3_db_handle(stmt_), rc,
                              "cannot bind parameter " + std::to_string(index) + " of \"" + sqlite3_sql(stmt_) + "\"");
}

StatementUse& StatementUse::Bind(int index, std::int64_t value) {
  Keep(sqlite3_bind_int64(stmt_, index, value), index);
  return *this;
}

StatementUse& StatementUse::Bind(int index, double value) {
  Keep(sqlite3_bind_double(stmt_, index, value), index);
  return *this;
}

StatementUse& StatementUse::Bind(int index, std::string_view text) {
  Keep(sqlite3_bind_text64(stmt_, index, text.data(), text.size(), SQLITE_STATIC, SQLITE_UTF8), index);
  return *this;
}

StatementUse& StatementUse::BindBlob(int index, std::span<const std::uint8_t> bytes) {
  // A null pointer would bind NULL, not an empty blob.
  Keep(bytes.empty() ? sqlite3_bind_zeroblob(stmt_, index, 0)
                     : sqlite3_bind_blob64(stmt_, index, bytes.data(), bytes.size(), SQLITE_STATIC),
       index);
  return *this;
}

StatementUse& StatementUse::BindNull(int index) {
  Keep(sqlite3_bind_null(stmt_, index), index);
  return *this;
}

Result<bool> StatementUse::Step() {
  if (!bind_status_.ok()) return bind_status_;
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  return SqliteStatus(sqlite3_db_handle(stmt_), rc, sqlite3_sql(stmt_));
}

Status StatementUse::Run() {
  Result<bool> row = Step();
  if (!row.ok()) return row.status();
  if (*row) return InternalError(std::string("unexpected row from \"") + sqlite3_sql(stmt_) + "\"");
  return Status::Ok();
}

std::string_view StatementUse::Text(int column) const {
  const unsigned char* text = sqlite3_column_text(stmt_, column);
  const int size = sqlite3_column_bytes(stmt_, column);
  return text == nullptr ? std::string_view() : std::string_view(reinterpret_cast<const char*>(text),
                                                                 static_cast<std::size_t>(size));
}

std::span<const std::uint8_t> StatementUse::Blob(int column) const {
  const void* data = sqlite3_column_blob(stmt_, column);
  const int size = sqlite3_column_bytes(stmt_, column);
  if (data == nullptr) return {};
  return {static_cast<const std::uint8_t*>(data), static_cast<std::size_t>(size)};
}

// ---------------------------------------------------------------- Transaction

namespace {

Status RunControl(Statement& statement) {
  StatementUse use(statement);
  return use.Run();
}

}  // namespace

Result<Transaction> Transaction::Begin(Connection& connection, TransactionKind kind) {
  Statement& begin = kind == TransactionKind::kImmediate ? connection.control_->begin_immediate
                                                         : connection.control_->begin_deferred;
  if (Status s = RunControl(begin); !s.ok()) return s;
  return Transaction(&connection);
}

Transaction::Transaction(Transaction&& other) noexcept : connection_(std::exchange(other.connection_, nullptr)) {}

Transaction::~Transaction() {
  if (connection_ != nullptr && connection_->InTransaction()) (void)RunControl(connection_->control_->rollback);
}

Status Transaction::Commit() {
  if (connection_ == nullptr) return InternalError("commit of a finished transaction");
  Status s = RunControl(connection_->control_->commit);
  if (s.ok()) connection_ = nullptr;
  return s;
}

Result<Savepoint> Savepoint::Begin(Connection& connection) {
  if (Status s = RunControl(connection.control_->savepoint); !s.ok()) return s;
  return Savepoint(&connection);
}

Savepoint::Savepoint(Savepoint&& other) noexcept : connection_(std::exchange(other.connection_, nullptr)) {}

Savepoint::~Savepoint() {
  if (connection_ == nullptr || !connection_->InTransaction()) return;
  (void)RunControl(connection_->control_->rollback_to);
  (void)RunControl(connection_->control_->release);
}

Status Savepoint::Release() {
  if (connection_ == nullptr) return InternalError("release of a finished savepoint");
  Status s = RunControl(connection_->control_->release);
  if (s.ok()) connection_ = nullptr;
  return s;
}

}  // namespace placerec::storage
