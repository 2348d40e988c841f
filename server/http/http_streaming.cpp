// The answers that outlive their handler: a batch run answered with padding while it computes
// (RunBatchRoute) and a session's Server-Sent Events stream (ServeEvents).
#include <algorithm>

#include "http_server_impl.hpp"

namespace quadlab {

// A batch run (issue 12, item 4). httplib 0.11.4 cannot tell that a client went away while a
// handler computes, and a client that closes its socket normally sends only a FIN, which a
// half-closed client (one that sent its whole request and waits for the answer) sends too:
// only a write shows the difference (the second write to a closed peer fails). So the handler
// runs on a thread of its own with a cancel flag; a run that takes longer than
// batch_commit_ms is answered 200 with a chunked body, and a byte is written while it computes;
// a failed write cancels the run: the core stops within kCancelPollSteps steps and the batch
// slot is free at once. JSON gets a space every batch_pad_ms (white space before the value).
// CSV has no white space to spare, but its first line depends on no run (SeriesCsvHeader):
// it goes out one byte at a time, every batch_pad_ms or every 1/40 of the time spent so far,
// whichever is longer, so that its 400 bytes outlast any run the step budget allows (hours)
// and a client that left is seen within 2.5 % of the run's time. The answer's bytes are the
// same as an unpadded one's (JSON: after its leading spaces). The status is then fixed: an
// error after that point (only a cancellation at shutdown can happen; the request was
// validated before) ends the transfer without its last chunk.
void HttpServer::Impl::RunBatchRoute(const std::function<ApiResponse(const ApiRequest&)>& handler,
                                     ApiRequest q, httplib::Response& res) {
  auto job = std::make_shared<BatchJob>();
  {
    std::lock_guard lk(batches_m);
    if (stopping) job->cancel = true;
    batches.insert(job);
  }
  auto forget = [this, job] {
    std::lock_guard lk(batches_m);
    batches.erase(job);
  };
  const auto fmt = q.query.find("format");
  const bool csv = fmt != q.query.end() && fmt->second == "csv";
  q.cancel = &job->cancel;
  const auto t0 = std::chrono::steady_clock::now();
  job->result = std::async(std::launch::async, [handler, q = std::move(q)] { return handler(q); });
  if (job->result.wait_for(std::chrono::milliseconds(opt.batch_commit_ms)) ==
      std::future_status::ready) {
    const ApiResponse a = job->result.get();
    forget();
    Apply(a, res);
    return;
  }
  res.status = 200;
  res.set_header("Cache-Control", "no-store");
  const auto pad = std::chrono::milliseconds(std::max(10, opt.batch_pad_ms));
  // What has been sent while the run computes: JSON's spaces (not part of the answer), or the
  // first `sent` bytes of the CSV answer.
  auto sent = std::make_shared<std::size_t>(0);
  res.set_chunked_content_provider(
      csv ? "text/csv; charset=utf-8" : "application/json",
      [job, pad, csv, t0, sent](std::size_t, httplib::DataSink& sink) {
        const std::string& header = SeriesCsvHeader();
        for (;;) {
          auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(pad);
          if (csv) {
            const auto spent = std::chrono::steady_clock::now() - t0;
            wait =
                std::max(wait, std::chrono::duration_cast<std::chrono::milliseconds>(spent / 40));
          }
          if (job->result.wait_for(wait) == std::future_status::ready) {
            const ApiResponse a = job->result.get();
            if (a.status != 200) return false;  // too late for its status: cut short
            std::size_t off = 0;
            if (csv) {
              // (Every 200 CSV answer starts with its header; cut short if one did not.)
              if (a.body.compare(0, *sent, header, 0, *sent) != 0) return false;
              off = *sent;
            }
            constexpr std::size_t kPiece = 1 << 20;
            for (; off < a.body.size(); off += kPiece)
              if (!sink.write(a.body.data() + off, std::min(kPiece, a.body.size() - off)))
                return false;
            sink.done();
            return true;
          }
          // The probe: a space, or the CSV header's next byte (the last one is kept for the
          // answer, so that a header alone never looks like a whole empty answer).
          bool ok = true;
          if (!csv)
            ok = sink.write(" ", 1);
          else if (*sent + 1 < header.size())
            ok = sink.write(header.data() + (*sent)++, 1);
          if (!ok) {  // the client is gone (a reset or a failed write)
            job->cancel = true;
            return false;
          }
        }
      },
      [job, forget](bool) {
        job->cancel = true;  // (no effect once the run is over)
        if (job->result.valid()) job->result.wait();
        forget();
      });
}

void HttpServer::Impl::ServeEvents(const httplib::Request& req, httplib::Response& res) {
  auto session = sessions.Find(req.matches[1].str());
  if (!session) {
    SendError(res, MakeError(404, "not_found", "no session '" + req.matches[1].str() + "'", "id"));
    return;
  }
  if (stopping) {
    SendError(res, MakeError(503, "limit_reached", "the server is shutting down"));
    return;
  }
  if (++api.open_streams > opt.max_streams) {
    --api.open_streams;
    SendError(res, MakeError(503, "limit_reached",
                             "at most " + std::to_string(opt.max_streams) +
                                 " open event streams; close one (one EventSource per page)"));
    return;
  }
  // Viewers cannot take the slots kept for operators (issue 20).
  const bool viewer = RoleOf(req) == Role::kViewer;
  if (viewer) {
    const std::size_t kept = opt.operator_streams
                                 ? std::min(opt.operator_streams, opt.max_streams - 1)
                                 : opt.max_streams / 4;
    if (++viewer_streams > opt.max_streams - kept) {
      --viewer_streams;
      --api.open_streams;
      SendError(res, MakeError(503, "limit_reached",
                               "every event stream open to viewers is in use (" +
                                   std::to_string(opt.max_streams - kept) +
                                   "; the others are kept for operators)"));
      return;
    }
  }
  ++session->streams;
  struct StreamState {
    std::shared_ptr<SseHub> hub;
    SseHub::Cursor cursor;
    bool first{true};
    std::vector<SseHub::Message> msgs;
  };
  auto st = std::make_shared<StreamState>();
  st->hub = session->hub();
  st->cursor = st->hub->NewCursor();
  const int heartbeat = std::max(50, opt.heartbeat_ms);
  const int retry = opt.retry_ms;
  res.set_header("Cache-Control", "no-cache");
  res.set_header("X-Accel-Buffering", "no");
  // Exactly "text/event-stream": with a charset httplib may compress and never flush.
  res.set_chunked_content_provider(
      "text/event-stream",
      [this, st, heartbeat, retry](std::size_t, httplib::DataSink& sink) {
        if (st->first) {
          st->first = false;
          const std::string hello = "retry: " + std::to_string(retry) + "\n: quadlab\n\n";
          if (!sink.write(hello.data(), hello.size())) return false;
        }
        st->msgs.clear();
        if (stopping ||
            !st->hub->Wait(st->cursor, std::chrono::milliseconds(heartbeat), st->msgs)) {
          // Server stopping: drop the connection (false) rather than end the response cleanly.
          // After a clean end httplib keeps the connection for the client's next request, up
          // to keep_alive_timeout_s, and Stop() joins every worker: with 100 open streams whose
          // clients keep their connections (as browsers do), Stop() took 2.0 s
          // (tests/server/faults_test.cpp, ShutdownWithHundredOpenStreams...).
          if (stopping) return false;
          sink.done();  // session deleted: end the stream
          return true;
        }
        if (st->msgs.empty()) return sink.write(": hb\n\n", 6);
        for (const auto& m : st->msgs)
          if (!sink.write(m->data(), m->size())) return false;  // client gone
        return true;
      },
      [this, session, viewer](bool) {
        --api.open_streams;
        --session->streams;
        if (viewer) --viewer_streams;
      });
}

}  // namespace quadlab
