// The site's live event stream (WebSocket, DESIGN section 3) that reconnects by itself with
// exponential backoff and jitter, and tells its state to a connection indicator.

const FIRST_RETRY_MS = 500;
const MAX_RETRY_MS = 30_000;

export class LiveStream {
  /**
   * `onEvent(event)` gets each decoded JSON event; `onState({state, retryInMs, attempt})` gets
   * "connecting", "open" (after which callers should refetch state they may have missed) and
   * "closed" with the delay before the next attempt.
   */
  constructor(url, { onEvent, onState }) {
    this.url = url;
    this.onEvent = onEvent;
    this.onState = onState;
    this.attempt = 0;
    this.socket = null;
    this.timer = null;
    this.stopped = false;
    this.connect();
  }

  connect() {
    if (this.stopped) return;
    this.onState({ state: 'connecting', attempt: this.attempt });
    let socket;
    try {
      socket = new WebSocket(this.url);
    } catch {
      this.scheduleRetry();
      return;
    }
    this.socket = socket;
    socket.addEventListener('open', () => {
      this.attempt = 0;
      this.onState({ state: 'open', attempt: 0 });
    });
    socket.addEventListener('message', (message) => {
      if (typeof message.data !== 'string') return;
      let event;
      try {
        event = JSON.parse(message.data);
      } catch {
        return;
      }
      this.onEvent(event);
    });
    socket.addEventListener('close', () => {
      if (this.socket === socket) this.scheduleRetry();
    });
    // An error is always followed by close, which schedules the retry.
  }

  scheduleRetry() {
    this.socket = null;
    if (this.stopped) return;
    const ceiling = Math.min(MAX_RETRY_MS, FIRST_RETRY_MS * 2 ** this.attempt);
    const delay = Math.round(ceiling / 2 + Math.random() * (ceiling / 2));
    this.attempt += 1;
    this.onState({ state: 'closed', retryInMs: delay, attempt: this.attempt });
    this.timer = setTimeout(() => this.connect(), delay);
  }

  stop() {
    this.stopped = true;
    clearTimeout(this.timer);
    if (this.socket) {
      const socket = this.socket;
      this.socket = null;
      socket.close();
    }
  }
}
