// `voxflow compare` and `voxflow regress`: image metrics and headless regression renders.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli.hpp"
#include "cli_internal.hpp"
#include "voxflow/core/workspace.hpp"
#include "voxflow/io/image_io.hpp"
#include "voxflow/reference/image_metrics.hpp"

namespace voxflow::cli {

namespace fs = std::filesystem;

namespace {

const char* kCompareHelp =
    "usage: voxflow compare A B [--threshold T] [--max-fail-fraction F] [--diff FILE]\n"
    "                       [--amplify K]\n"
    "\n"
    "Compares two images on linear premultiplied RGBA and prints RMSE, PSNR, the maximum and\n"
    "mean absolute error and the fraction of pixels with a channel differing by more than T\n"
    "(default 1/255). Writes |A - B| * K (default 10) to FILE (default: A's name with\n"
    ".diff.png). Exits with 5 when more than F (default 0) of the pixels exceed T.\n";

const char* kRegressHelp =
    "usage: voxflow regress [--config FILE] [-o DIR] [--update] [--gl auto|egl|osmesa] [-q]\n"
    "\n"
    "Renders every case of FILE (default regression/regression.yaml) headless, in one process,\n"
    "and compares each export with the case's reference PNG beside FILE, allowing a per-pixel\n"
    "threshold and a fraction of failing pixels per case. Writes outputs, amplified diffs and\n"
    "an HTML report to DIR (default out/regression). --update rewrites the references from\n"
    "this run instead. Exits with 5 when a case fails.\n";

std::string htmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '&':
        o += "&amp;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

struct RegressionCase {
  std::string name;
  fs::path workspace;
  std::vector<std::string> sets;
  double threshold = 2.0 / 255.0;
  double maxFailFraction = 0.001;
  std::string exportId;            // which ImageExport to compare when the workspace has several
  std::vector<std::string> needs;  // files ("data:NAME" for `make data`'s) the case needs
  int line = 0;
};

std::vector<RegressionCase> loadRegressionConfig(const fs::path& file) {
  ErrorContext where;
  where.file = file.string();
  if (!fs::exists(file)) throw Error("regression configuration not found", where);
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::Exception& e) {
    where.line = e.mark.line + 1;
    throw Error("not valid YAML: " + e.msg, where);
  }
  if (!root["cases"] || !root["cases"].IsSequence()) {
    throw Error("needs a list 'cases'", where);
  }
  std::vector<RegressionCase> cases;
  for (const YAML::Node& c : root["cases"]) {
    RegressionCase rc;
    rc.line = yamlLine(c);
    where.line = rc.line;
    if (!c.IsMap() || !c["name"] || !c["workspace"]) {
      throw Error("a case needs 'name' and 'workspace'", where);
    }
    for (const auto& kv : c) {
      const std::string k = kv.first.Scalar();
      if (k != "name" && k != "workspace" && k != "set" && k != "threshold" &&
          k != "maxFailFraction" && k != "export" && k != "needs") {
        throw Error(
            "unknown key '" + k +
                "' (allowed: name, workspace, set, threshold, maxFailFraction, export, needs)",
            where);
      }
    }
    rc.name = c["name"].Scalar();
    rc.workspace = (file.parent_path() / c["workspace"].Scalar()).lexically_normal();
    if (c["export"]) rc.exportId = c["export"].Scalar();
    if (c["needs"]) {
      for (const YAML::Node& n : c["needs"]) rc.needs.push_back(n.Scalar());
    }
    if (c["set"]) {
      for (const YAML::Node& s : c["set"]) rc.sets.push_back(s.Scalar());
    }
    withErrorContext(where, [&] {
      if (c["threshold"]) rc.threshold = parseFraction(c["threshold"].Scalar(), "threshold");
      if (c["maxFailFraction"]) {
        rc.maxFailFraction = parseFraction(c["maxFailFraction"].Scalar(), "maxFailFraction");
      }
    });
    for (const RegressionCase& other : cases) {
      if (other.name == rc.name) throw Error("two cases are named '" + rc.name + "'", where);
    }
    cases.push_back(rc);
  }
  return cases;
}

struct CaseResult {
  std::string status;  // pass, FAIL, ERROR, updated
  std::string detail;
  double wallMs = 0.0;
  reference::ImageMetrics metrics;
  bool compared = false;
};

// Copies through writeFileAtomically: `regress --update` replaces reference images, which must
// never be left half-written.
void copyFile(const fs::path& from, const fs::path& to) {
  std::ifstream in(from, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  if (!in.good() && !in.eof()) {
    ErrorContext c;
    c.file = to.string();
    throw Error("cannot copy '" + from.string() + "': reading it failed", c, ErrorKind::Output);
  }
  writeFileAtomically(to, bytes);
}

void writeReport(const fs::path& dir, const std::vector<RegressionCase>& cases,
                 const std::vector<CaseResult>& results, const fs::path& config) {
  std::ostringstream h;
  int failed = 0;
  int skipped = 0;
  for (const auto& r : results) {
    failed += r.status == "FAIL" || r.status == "ERROR";
    skipped += r.status == "skip";
  }
  h << "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>voxflow regression</title>\n"
       "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
       "td,th{border:1px solid "
       "#ccc;padding:6px;vertical-align:top}td:nth-child(2){min-width:16em}img{width:256px;"
       "image-rendering:pixelated;background:#888}.pass{color:#070}.FAIL,.ERROR{color:#b00;"
       "font-weight:bold}.updated{color:#05a}</style></head><body>\n";
  h << "<h1>voxflow regression renders</h1>\n<p>" << results.size() << " cases from <code>"
    << htmlEscape(fs::relative(config).string())
    << "</code>: " << (results.size() - static_cast<std::size_t>(failed + skipped)) << " passed, "
    << failed << " failed, " << skipped
    << " skipped (data not fetched).</p>\n<table><tr><th>case</th><th>status</th><th>output</th>"
       "<th>reference</th><th>|diff| &times; 10</th></tr>\n";
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const auto& c = cases[i];
    const auto& r = results[i];
    h << "<tr><td><b>" << htmlEscape(c.name) << "</b><br><code>"
      << htmlEscape(c.workspace.filename().string()) << "</code>";
    for (const auto& s : c.sets) h << "<br><code>--set " << htmlEscape(s) << "</code>";
    h << std::defaultfloat << "<br>threshold " << std::setprecision(3) << c.threshold * 255.0
      << "/255, allowed " << c.maxFailFraction * 100.0 << "%</td><td class=\"" << r.status << "\">"
      << r.status << "<br>" << std::fixed << std::setprecision(1) << r.wallMs << " ms";
    if (r.compared) h << "<br>" << htmlEscape(r.metrics.summary());
    if (!r.detail.empty()) h << "<br>" << htmlEscape(r.detail);
    h << "</td>";
    for (const char* suffix : {".png", ".reference.png", ".diff.png"}) {
      const std::string name = c.name + suffix;
      h << "<td>";
      if (fs::exists(dir / name)) h << "<img src=\"" << htmlEscape(name) << "\">";
      h << "</td>";
    }
    h << "</tr>\n";
  }
  h << "</table></body></html>\n";
  writeFileAtomically(dir / "index.html", h.str());
}

}  // namespace

int cmdCompare(const Options& o, std::ostream& out, std::ostream&) {
  if (o.help) {
    out << kCompareHelp;
    return kOk;
  }
  if (o.positional.size() != 2) throw usage("compare needs two images, A and B");
  const double threshold = parseFraction(o.value("--threshold", "1/255"), "--threshold");
  const double maxFail = parseFraction(o.value("--max-fail-fraction", "0"), "--max-fail-fraction");
  const double amplify = parseFraction(o.value("--amplify", "10"), "--amplify");
  const fs::path a = o.positional[0], b = o.positional[1];
  fs::path diff = o.value("--diff");
  if (diff.empty()) diff = a.parent_path() / (a.stem().string() + ".diff.png");
  const auto ia = io::readImage(a);
  const auto ib = io::readImage(b);
  const reference::ImageMetrics m = reference::compareImages(*ia, *ib, threshold);
  io::writeImage(*reference::amplifiedDifference(*ia, *ib, amplify), diff);
  out << std::setprecision(6) << "rmse " << m.rmse << "\npsnr_db " << m.psnr << "\nmax_abs "
      << m.maxAbs << " (" << m.maxAbs * 255.0 << "/255)\nmean_abs " << m.meanAbs
      << "\nfail_fraction " << m.failFraction() << " (" << m.failPixels << " of " << m.pixels
      << " pixels over " << threshold * 255.0 << "/255)\ndiff " << diff.string() << "\n";
  if (m.failFraction() > maxFail) {
    out << "FAIL: " << m.failFraction() * 100.0 << "% of pixels exceed the threshold (allowed "
        << maxFail * 100.0 << "%)\n";
    return kCompareFailed;
  }
  return kOk;
}

int cmdRegress(const Options& o, std::ostream& out, std::ostream& err) {
  if (o.help) {
    out << kRegressHelp;
    return kOk;
  }
  if (!o.positional.empty()) throw usage("regress takes no positional arguments");
  const fs::path config = fs::absolute(o.value("--config", "regression/regression.yaml"));
  const fs::path dir = fs::absolute(o.output.empty() ? "out/regression" : o.output);
  const bool update = o.flag("--update");
  const auto cases = loadRegressionConfig(config);
  fs::create_directories(dir);
  auto ctx = makeEvaluationContext(o.gl, o.quiet, out, err);

  std::vector<CaseResult> results;
  int skipped = 0;
  int failed = 0;
  for (const RegressionCase& c : cases) {
    CaseResult r;
    const fs::path output = dir / (c.name + ".png");
    const fs::path referencePng = config.parent_path() / (c.name + ".png");
    for (const char* suffix : {".png", ".reference.png", ".diff.png"}) {
      std::error_code ec;
      fs::remove(dir / (c.name + suffix), ec);
    }
    std::string missing;
    for (const std::string& n : c.needs) {
      const fs::path p =
          n.rfind("data:", 0) == 0 ? dataDirectory() / n.substr(5) : config.parent_path() / n;
      if (!fs::exists(p)) missing += (missing.empty() ? "" : ", ") + p.string();
    }
    if (!missing.empty()) {
      r.status = "skip";
      r.detail = "needs " + missing + " (make data)";
      ++skipped;
      out << std::left << std::setw(8) << r.status << std::setw(20) << c.name << r.detail << "\n";
      results.push_back(r);
      continue;
    }
    try {
      Options wo;
      wo.positional = {c.workspace.string()};
      wo.sets = c.sets;
      auto net = loadWithSets(wo);
      auto ex = exports(*net);
      if (!c.exportId.empty()) {
        // Only the named export runs (the others are removed, so nothing feeds only them).
        ImageExport* chosen = nullptr;
        for (ImageExport* e : ex) {
          if (e->identifier() == c.exportId) {
            chosen = e;
          } else {
            net->remove(e->identifier());
          }
        }
        if (!chosen) throw Error("the workspace has no ImageExport '" + c.exportId + "'");
        ex = {chosen};
      }
      if (ex.size() != 1) {
        throw Error(
            "a regression workspace needs exactly one ImageExport (or 'export: ID'), it "
            "has " +
            std::to_string(ex.size()));
      }
      ex[0]->file.set(output.string());
      ex[0]->quiltName.set(false);  // the case's own name, whatever the image holds
      Evaluator evaluator(*net);
      evaluator.setGpuTimerFactory(gpuTimers(*ctx));
      r.wallMs = evaluator.evaluate(*ctx).wallMs;
      if (update) {
        copyFile(output, referencePng);
        r.status = "updated";
        r.detail = "reference rewritten: " + referencePng.string();
      } else if (!fs::exists(referencePng)) {
        r.status = "FAIL";
        r.detail = "no reference image " + referencePng.string() +
                   " (make one with voxflow regress --update)";
      } else {
        copyFile(referencePng, dir / (c.name + ".reference.png"));
        const auto produced = io::readImage(output);
        const auto expected = io::readImage(referencePng);
        if (produced->size() != expected->size()) {
          r.status = "FAIL";
          r.detail = "size " + std::to_string(produced->size().x) + " x " +
                     std::to_string(produced->size().y) + " differs from the reference's " +
                     std::to_string(expected->size().x) + " x " +
                     std::to_string(expected->size().y);
        } else {
          r.metrics = reference::compareImages(*produced, *expected, c.threshold);
          r.compared = true;
          io::writeImage(*reference::amplifiedDifference(*produced, *expected, 10.0),
                         dir / (c.name + ".diff.png"));
          r.status = r.metrics.failFraction() <= c.maxFailFraction ? "pass" : "FAIL";
        }
      }
    } catch (const Error& e) {
      ErrorContext where;
      where.file = config.string();
      where.line = c.line;
      r.status = "ERROR";
      r.detail = e.nestedIn(where).what();
    }
    failed += r.status == "FAIL" || r.status == "ERROR";
    out << std::left << std::setw(8) << r.status << std::setw(20) << c.name << std::right
        << std::fixed << std::setprecision(1) << std::setw(9) << r.wallMs << " ms  "
        << (r.compared ? r.metrics.summary() : r.detail) << "\n";
    if (r.compared && r.status == "FAIL") {
      out << "        allowed: " << c.maxFailFraction * 100.0 << "% over " << c.threshold * 255.0
          << "/255\n";
    }
    results.push_back(r);
  }
  writeReport(dir, cases, results, config);
  out << cases.size() - static_cast<std::size_t>(failed + skipped) << " passed, " << failed
      << " failed, " << skipped << " skipped; report: " << (dir / "index.html").string() << "\n";
  return failed ? kCompareFailed : kOk;
}

}  // namespace voxflow::cli
