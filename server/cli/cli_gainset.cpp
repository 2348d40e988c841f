// `quadlab gainset ...`: works on DIR/quadlab.db directly (a running server on the same folder
// sees the change at its next read; SQLite's locking and the busy timeout order the writes).
#include "cli_gainset.hpp"

#include <signal.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>

#include "gainset_api.hpp"

namespace quadlab {

namespace {

constexpr const char* kGainSetHelp =
    R"(usage: quadlab gainset COMMAND [options]

The saved gain sets of a data folder (DIR/quadlab.db), as JSON of the API's schema
(GET /api/gainsets/{name}).

  list                         name, last change, values that differ from the defaults, note
  show NAME                    the set as JSON (every controller key) on standard output
  export NAME [--out FILE]     the same JSON into FILE (default: standard output)
  import FILE [--name NAME] [--replace]
                               saves a JSON file (from export, a GET, or by hand: {"note",
                               "params": {key: value}}); keys left out take their defaults,
                               keys unknown today are dropped with a warning, a value out of
                               range refuses the file. An existing set is replaced only with
                               --replace.
  delete NAME                  removes a set

  --data DIR                   data folder (default $XDG_DATA_HOME/quadlab, else
                               ~/.local/share/quadlab)
Exit status: 0 ok, 1 no such set, 2 bad arguments or an unusable data folder.
)";

struct Exit {
  int code;
  std::string message;
};

std::unique_ptr<GainSetStore> OpenStore(const std::string& given) {
  std::string why;
  const std::string dir = ResolveDataDir(given, &why);
  if (dir.empty()) throw Exit{2, why};
  try {
    return GainSetStore::Open(dir);
  } catch (const StoreOpenError& e) {
    throw Exit{2, std::string("data: ") + e.what()};
  }
}

std::string ReadFileOrThrow(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Exit{2, "cannot read '" + path + "'"};
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

int Main(const std::vector<std::string>& args) {
  if (args.empty()) throw Exit{2, "a command is needed (list, show, export, import, delete)"};
  const std::string cmd = args[0];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    std::fputs(kGainSetHelp, stdout);
    return 0;
  }
  std::string data, out, name_opt;
  bool replace = false;
  std::vector<std::string> pos;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw Exit{2, a + " needs a value"};
      return args[++i];
    };
    if (a == "--data") {
      data = value();
      if (data.empty()) throw Exit{2, "--data needs a folder"};
    } else if (a == "--out") {
      out = value();
    } else if (a == "--name") {
      name_opt = value();
    } else if (a == "--replace") {
      replace = true;
    } else if (a == "--help" || a == "-h") {
      std::fputs(kGainSetHelp, stdout);
      return 0;
    } else if (!a.empty() && a[0] == '-') {
      throw Exit{2, "unknown option '" + a + "' (see --help)"};
    } else {
      pos.push_back(a);
    }
  }
  auto need = [&](std::size_t n, const char* what) {
    if (pos.size() != n) throw Exit{2, cmd + " needs " + what};
  };
  try {
    if (cmd == "list") {
      need(0, "no argument");
      auto store = OpenStore(data);
      const auto list = store->List();
      std::printf("%-32s %-24s %7s  %s\n", "name", "updated", "changed", "note");
      for (const auto& r : list) {
        const Json j = GainSetToJson(r, false);
        std::printf("%-32s %-24s %7zu  %s\n", r.name.c_str(), IsoTime(r.updated_ms).c_str(),
                    j["non_default"].get<std::size_t>(), r.note.substr(0, 60).c_str());
      }
      std::fprintf(stderr, "%zu set(s) in %s\n", list.size(), store->path().c_str());
      return 0;
    }
    if (cmd == "show" || cmd == "export") {
      need(1, "a set name");
      if (cmd == "show" && !out.empty())
        throw Exit{2, "show writes to standard output; use export --out"};
      if (auto e = CheckReadableName(pos[0])) throw Exit{2, e->message};
      auto store = OpenStore(data);
      auto r = store->Get(pos[0]);
      if (!r) throw Exit{1, "no gain set '" + pos[0] + "' in " + store->path()};
      const Json j = GainSetToJson(*r, true);
      for (const auto& w : j["warnings"])
        std::fprintf(stderr, "warning: %s\n", w.get<std::string>().c_str());
      const std::string text = j.dump(2) + "\n";
      if (out.empty() || out == "-") {
        std::fwrite(text.data(), 1, text.size(), stdout);
      } else {
        std::ofstream f(out, std::ios::binary);
        f << text;
        if (!f) throw Exit{2, "cannot write '" + out + "'"};
      }
      return 0;
    }
    if (cmd == "import") {
      need(1, "a JSON file");
      auto parsed = ParseJsonBody(ReadFileOrThrow(pos[0]));
      if (!parsed) throw Exit{2, pos[0] + ": " + parsed.error().message};
      const Json& j = parsed.value();
      std::string name = name_opt;
      if (name.empty() && j.is_object() && j.contains("name") && j["name"].is_string())
        name = j["name"].get<std::string>();
      if (name.empty()) throw Exit{2, pos[0] + " has no \"name\"; give --name NAME"};
      if (std::string why = GainSetNameError(name); !why.empty())
        throw Exit{2, "'" + name + "': " + why};
      auto put = DecodeGainSetPutJson(j);
      if (!put) throw Exit{2, pos[0] + ": " + put.error().message};
      if (put.value().from_session) throw Exit{2, pos[0] + ": from_session needs a live server"};
      // Old or foreign files: keys unknown today (or not gains) are dropped with a warning.
      GainSetPut p = put.value();
      std::vector<ParamError> kept;
      for (const auto& e : p.params.errors) {
        if (e.code == "unknown_parameter")
          std::fprintf(stderr, "warning: %s: dropped\n", e.message.c_str());
        else
          kept.push_back(e);
      }
      p.params.errors = kept;
      GainValues gains;
      for (const auto& kv : p.params.values) {
        if (!IsGainKey(kv.first))
          std::fprintf(stderr, "warning: '%s' is not a controller gain: dropped\n",
                       kv.first.c_str());
        else
          gains.push_back(kv);
      }
      p.params.values = gains;
      auto rec = GainSetFromPut(name, p);
      if (!rec) {
        std::string msg = pos[0] + ": " + rec.error().message;
        for (const auto& e : rec.error().errors) msg += "\n  " + e.message;
        throw Exit{2, msg};
      }
      auto store = OpenStore(data);
      if (!replace && store->Get(name))
        throw Exit{2, "a set named '" + name + "' exists; add --replace to replace it"};
      const bool created = store->Put(rec.value());
      std::fprintf(stderr, "%s '%s' in %s\n", created ? "created" : "replaced", name.c_str(),
                   store->path().c_str());
      return 0;
    }
    if (cmd == "delete") {
      need(1, "a set name");
      if (auto e = CheckReadableName(pos[0])) throw Exit{2, e->message};
      auto store = OpenStore(data);
      if (!store->Delete(pos[0])) throw Exit{1, "no gain set '" + pos[0] + "' in " + store->path()};
      return 0;
    }
  } catch (const sql::SqliteError& e) {
    throw Exit{2, std::string("data: ") + e.what()};
  }
  throw Exit{2, "unknown command '" + cmd + "' (list, show, export, import, delete)"};
}

}  // namespace

int GainSetMain(const std::vector<std::string>& args) {
  signal(SIGXFSZ, SIG_IGN);  // a file-size limit fails the write, it does not kill us
  try {
    return Main(args);
  } catch (const Exit& e) {
    std::fprintf(stderr, "quadlab gainset: %s\n", e.message.c_str());
    return e.code;
  }
}

}  // namespace quadlab
