-- wrk script. Each request is either a random line of $REQUESTS (a file of request paths with
-- their query), or, without it, a random range of one of the paths in $RANGES (a file of lines
-- "PATH FRAMES"), RANGE_FRAMES long, with QUERY appended ("format=npy"). done() prints one line
-- of JSON: requests per second, mean, p50 and p99 latency in ms, errors.
local targets = {}
local paths = {}
local frames = {}

local function load()
  local fixed = os.getenv("REQUESTS")
  local file = assert(io.open(fixed or os.getenv("RANGES"), "r"))
  for line in file:lines() do
    if fixed then
      if #line > 0 then targets[#targets + 1] = line end
    else
      local path, n = line:match("^(%S+) (%d+)$")
      if path then
        paths[#paths + 1] = path
        frames[#frames + 1] = tonumber(n)
      end
    end
  end
  file:close()
end

local length = tonumber(os.getenv("RANGE_FRAMES") or "24")
local query = os.getenv("QUERY") or "format=json"

function init(args)
  load()
  math.randomseed(os.time() + tonumber(tostring({}):sub(8), 16) % 1000)
end

function request()
  if #targets > 0 then return wrk.format("GET", targets[math.random(#targets)]) end
  local i = math.random(#paths)
  local first = math.random(0, math.max(0, frames[i] - length))
  local to = math.min(frames[i], first + length)
  return wrk.format("GET", paths[i] .. "?from=" .. first .. "&to=" .. to .. "&" .. query)
end

function done(summary, latency, requests)
  local errors = summary.errors.connect + summary.errors.read + summary.errors.write +
                 summary.errors.status + summary.errors.timeout
  io.write(string.format(
    '{"requests_per_s": %.0f, "mean_ms": %.3f, "p50_ms": %.3f, "p99_ms": %.3f, ' ..
    '"p99_over_mean": %.2f, "requests": %d, "errors": %d}\n',
    summary.requests / (summary.duration / 1e6), latency.mean / 1000,
    latency:percentile(50) / 1000, latency:percentile(99) / 1000,
    latency:percentile(99) / math.max(latency.mean, 1), summary.requests, errors))
end
