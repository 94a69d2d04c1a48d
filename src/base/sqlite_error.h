// The error kind (base/error.h) of a failed SQLite call, for the modules that
// keep their state in SQLite (llm's cache, memory).
//
// A file that is not a database, is corrupt or holds other tables is the
// input's fault (InputError); a database that is busy, locked, read-only,
// full or fails its I/O is the environment's (EnvironmentError).
#pragma once

#include <sqlite3.h>

#include <string>

#include "base/error.h"

namespace sarad {

[[noreturn]] inline void throw_sqlite_error(int result_code, const std::string& message) {
  switch (result_code & 0xff) {  // the primary code of an extended one
    case SQLITE_ERROR:
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
    case SQLITE_MISMATCH:
    case SQLITE_CONSTRAINT:
    case SQLITE_FORMAT:
    case SQLITE_RANGE:
      throw InputError(message);
    default:
      throw EnvironmentError(message);
  }
}

// Runs `sql` on `db`; a failure throws its kind as "<context>: <SQLite's message>".
inline void sqlite_exec(sqlite3* db, const char* sql, const std::string& context) {
  char* error = nullptr;
  const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &error);
  if (rc == SQLITE_OK) return;
  const std::string what = error ? error : "unknown error";
  sqlite3_free(error);
  throw_sqlite_error(rc, context + ": " + what);
}

}  // namespace sarad
