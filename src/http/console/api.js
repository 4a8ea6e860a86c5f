// Calls to the documented /v1 API, on the page's own origin, with the API
// key the user typed in (kept in memory only), and its problem details.

let apiKey = "";

/** Sets the API key sent as `Authorization: Bearer KEY` (empty: none). */
export function setApiKey(key) {
  apiKey = key.trim();
}

/** A problem details response (RFC 9457), or a failure to reach the service. */
export class Problem extends Error {
  constructor(status, body) {
    super(body.detail || body.title || `HTTP ${status}`);
    this.status = status;
    this.body = body;
  }

  /** The invalid members: `[{pointer, detail}]`, or one for the whole request. */
  get errors() {
    if (Array.isArray(this.body.errors) && this.body.errors.length > 0) {
      return this.body.errors;
    }
    return [{ pointer: this.body.pointer || "", detail: this.message }];
  }
}

/**
 * POSTs `body` as JSON to `path` and returns the response, or throws a
 * Problem. `accept` picks the representation; `signal` cancels.
 */
export async function post(path, body, { accept = "application/json", signal } = {}) {
  const headers = { "content-type": "application/json", accept };
  if (apiKey) headers.authorization = `Bearer ${apiKey}`;
  let response;
  try {
    response = await fetch(path, { method: "POST", headers, body: JSON.stringify(body), signal });
  } catch (e) {
    if (e.name === "AbortError") throw e;
    throw new Problem(0, { title: "The service cannot be reached", detail: `The service cannot be reached: ${e.message}` });
  }
  if (!response.ok) {
    let problem;
    try {
      problem = await response.json();
    } catch {
      problem = { title: response.statusText, detail: `HTTP ${response.status} ${response.statusText}` };
    }
    throw new Problem(response.status, problem);
  }
  return response;
}

/** POSTs and parses a JSON answer. */
export async function postJson(path, body, options = {}) {
  const response = await post(path, body, options);
  return response.json();
}

const SECRET_SLOT = "\u0000chaos secret\u0000";

/**
 * The request as a curl command line. The API key and a chaos secret stay
 * shell variables ($API_KEY, $CHAOS_SECRET): neither reaches
 * the clipboard or the screen.
 */
export function curl(path, body, accept) {
  const quote = (s) => `'${s.replaceAll("'", "'\\''")}'`;
  const url = new URL(path, window.location.href).href;
  const lines = [`curl -s ${quote(url)}`, "-H 'content-type: application/json'"];
  if (apiKey) lines.push('-H "authorization: Bearer $API_KEY"');
  if (accept && accept !== "application/json") lines.push(`-H ${quote(`accept: ${accept}`)}`);
  const keyed = typeof body.chaos?.seed?.secret === "string";
  const shown = keyed ? { ...body, chaos: { ...body.chaos, seed: { ...body.chaos.seed, secret: SECRET_SLOT } } } : body;
  const data = quote(JSON.stringify(shown)).replace(JSON.stringify(SECRET_SLOT), `"'"$CHAOS_SECRET"'"`);
  lines.push(`-d ${data}`);
  const command = lines.join(" \\\n  ");
  return keyed ? `# with CHAOS_SECRET set to the secret's hex digits\n${command}` : command;
}
