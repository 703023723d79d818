-- wrk script: every request is POST /v1/jobs/claim (a lease is taken and never
-- completed, so each 200 consumes one job). Counts 200 (claimed) and 204 (empty).
wrk.method = "POST"
wrk.path = "/v1/jobs/claim"
wrk.body = '{"worker": "wrk"}'
wrk.headers["Content-Type"] = "application/json"

local counts = {}
function setup(thread)
  table.insert(counts, thread)
end

function init(args)
  claimed, empty, other = 0, 0, 0
end

function response(status, headers, body)
  if status == 200 then claimed = claimed + 1
  elseif status == 204 then empty = empty + 1
  else other = other + 1 end
end

function done(summary, latency, requests)
  local c, e, o = 0, 0, 0
  for _, t in ipairs(counts) do
    c = c + t:get("claimed"); e = e + t:get("empty"); o = o + t:get("other")
  end
  local secs = summary.duration / 1e6
  io.write(string.format("LOAD claimed=%d empty=%d other=%d seconds=%.2f claims_per_s=%.0f requests_per_s=%.0f p50_ms=%.2f p90_ms=%.2f p99_ms=%.2f max_ms=%.2f\n",
    c, e, o, secs, c / secs, (c + e + o) / secs, latency:percentile(50) / 1000, latency:percentile(90) / 1000,
    latency:percentile(99) / 1000, latency.max / 1000))
end
