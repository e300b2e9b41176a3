// The page's WebSocket to the studio: reconnects, dispatches messages by type, and
// measures what reaches the page (state messages per second, delay since the server
// made each one). The studio serves the page, so its clock is this machine's.

/** Live statistics, read by the end-to-end test through window.__bomiStats. */
export const stats = {
  states: 0,
  ratePerS: 0,
  latencyMs: 0,
  latencyMaxMs: 0,
  latencies: [],
};
window.__bomiStats = stats;

function nowMs() {
  return performance.timeOrigin + performance.now();
}

function socketUrl(role) {
  const token = new URLSearchParams(location.search).get('token');
  const scheme = location.protocol === 'https:' ? 'wss' : 'ws';
  let url = `${scheme}://${location.host}/ws?role=${role}`;
  if (token) url += `&token=${encodeURIComponent(token)}`;
  return url;
}

/**
 * Connects as `role` ('console' or 'participant'). `handlers` has optional
 * `state(msg)`, `session(msg)`, `reply(msg)` and `status(text, ok)`. Returns
 * `send(action)`.
 */
export function connect(role, handlers) {
  let ws = null;
  let windowStart = nowMs();
  let windowCount = 0;
  const status = handlers.status || (() => {});

  function open() {
    ws = new WebSocket(socketUrl(role));
    ws.onopen = () => status('connected', true);
    ws.onclose = () => {
      status('disconnected — retrying', false);
      setTimeout(open, 1000);
    };
    ws.onmessage = (ev) => {
      const msg = JSON.parse(ev.data);
      if (msg.type === 'state') {
        const t = nowMs();
        const lat = t - msg.t_ms;
        stats.states += 1;
        stats.latencies.push(lat);
        if (stats.latencies.length > 2000) stats.latencies.shift();
        windowCount += 1;
        if (t - windowStart >= 1000) {
          stats.ratePerS = (windowCount * 1000) / (t - windowStart);
          const recent = stats.latencies.slice(-windowCount);
          stats.latencyMs = recent.reduce((a, b) => a + b, 0) / recent.length;
          stats.latencyMaxMs = Math.max(...recent);
          windowStart = t;
          windowCount = 0;
        }
        handlers.state && handlers.state(msg);
      } else if (msg.type === 'session') {
        handlers.session && handlers.session(msg);
      } else {
        handlers.reply && handlers.reply(msg);
      }
    };
  }
  open();
  return (action) => {
    if (ws && ws.readyState === WebSocket.OPEN) {
      ws.send(JSON.stringify(action));
      return true;
    }
    return false;
  };
}
