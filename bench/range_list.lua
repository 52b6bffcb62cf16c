-- wrk script: each request is a random line of $REQUESTS (a file of request paths with their
-- query). done() prints one line of JSON: requests per second, latency percentiles in ms,
-- errors.
local targets = {}

function init(args)
  local file = assert(io.open(os.getenv("REQUESTS"), "r"))
  for line in file:lines() do
    if #line > 0 then targets[#targets + 1] = line end
  end
  file:close()
  math.randomseed(os.time() + tonumber(tostring({}):sub(8), 16) % 1000)
end

function request()
  return wrk.format("GET", targets[math.random(#targets)])
end

function done(summary, latency, requests)
  local errors = summary.errors.connect + summary.errors.read + summary.errors.write +
                 summary.errors.status + summary.errors.timeout
  io.write(string.format(
    '{"requests_per_s": %.0f, "mean_ms": %.3f, "p50_ms": %.3f, "p99_ms": %.3f, ' ..
    '"requests": %d, "errors": %d}\n',
    summary.requests / (summary.duration / 1e6), latency.mean / 1000,
    latency:percentile(50) / 1000, latency:percentile(99) / 1000, summary.requests, errors))
end
