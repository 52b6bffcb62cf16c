// The page's startup steps as Performance API marks, each set once, for the benchmark
// (bench/viewer_bench.py) and for a person reading a trace.
export function mark(name) {
  if (performance.getEntriesByName(name).length === 0) performance.mark(name);
}
