#pragma once
// Small RAII helpers over the SQLite C API shared by Database and
// DatabaseWriter (internal to colmap_ext). Every failure becomes a
// deepaat::Error naming the database file.
#include <sqlite3.h>

#include <cstdint>
#include <string>

#include "colmap_ext/util/error.h"

namespace deepaat::sqlite {

inline std::string Describe(sqlite3* db, const std::string& path, const std::string& what) {
  return path + ": " + what + ": " + (db != nullptr ? sqlite3_errmsg(db) : "out of memory");
}

class Statement {
 public:
  Statement(sqlite3* db, const std::string& path, const std::string& sql) : db_(db), path_(path) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt_, nullptr) != SQLITE_OK) {
      const std::string message = Describe(db, path, "cannot prepare '" + sql + "'");
      sqlite3_finalize(stmt_);
      throw Error(message);
    }
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // True while a row is available; throws on error.
  bool Step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw Error(Describe(db_, path_, "query failed"));
  }
  void Reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }

  void BindInt64(int index, int64_t value) { Check(sqlite3_bind_int64(stmt_, index, value)); }
  void BindDouble(int index, double value) { Check(sqlite3_bind_double(stmt_, index, value)); }
  void BindNull(int index) { Check(sqlite3_bind_null(stmt_, index)); }
  void BindText(int index, const std::string& text) {
    Check(sqlite3_bind_text(stmt_, index, text.c_str(), static_cast<int>(text.size()),
                            SQLITE_TRANSIENT));
  }
  // The data must stay alive until Step().
  void BindBlob(int index, const void* data, size_t num_bytes) {
    Check(sqlite3_bind_blob64(stmt_, index, data, num_bytes, SQLITE_STATIC));
  }

  int64_t ColumnInt64(int col) const { return sqlite3_column_int64(stmt_, col); }
  double ColumnDouble(int col) const { return sqlite3_column_double(stmt_, col); }
  bool ColumnIsNull(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }
  std::string ColumnText(int col) const {
    const unsigned char* text = sqlite3_column_text(stmt_, col);
    return text == nullptr
               ? std::string()
               : std::string(reinterpret_cast<const char*>(text), sqlite3_column_bytes(stmt_, col));
  }
  // Blob pointer (nullptr for NULL or empty) and its size in bytes.
  const void* ColumnBlob(int col, size_t* num_bytes) const {
    const void* data = sqlite3_column_blob(stmt_, col);
    *num_bytes = static_cast<size_t>(sqlite3_column_bytes(stmt_, col));
    return data;
  }

 private:
  void Check(int rc) {
    if (rc != SQLITE_OK) throw Error(Describe(db_, path_, "cannot bind value"));
  }

  sqlite3* db_;
  std::string path_;
  sqlite3_stmt* stmt_ = nullptr;
};

inline void Exec(sqlite3* db, const std::string& path, const std::string& sql) {
  char* message = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message) != SQLITE_OK) {
    const std::string text = path + ": " + (message != nullptr ? message : "sqlite error");
    sqlite3_free(message);
    throw Error(text);
  }
}

}  // namespace deepaat::sqlite
