// Hash routes: #/console, #/live/7, #/runs?road=lateral, #/runs/7, #/compare?ids=1,2.

const routes = [];

/** Register a view for a path pattern such as "/runs/:id". */
export function route(pattern, view) {
  const names = [];
  const source = pattern.replace(/:(\w+)/g, (_, name) => {
    names.push(name);
    return "([^/]+)";
  });
  routes.push({ regex: new RegExp(`^${source}$`), names, view });
}

/** The current hash as {path, query}. */
export function current() {
  const hash = location.hash.replace(/^#/, "") || "/";
  const [path, search = ""] = hash.split("?");
  return { path, query: new URLSearchParams(search) };
}

/** The view for a path and its parameters, or null. */
export function match(path) {
  for (const { regex, names, view } of routes) {
    const found = regex.exec(path);
    if (found) {
      const params = Object.fromEntries(names.map((n, k) => [n, decodeURIComponent(found[k + 1])]));
      return { view, params };
    }
  }
  return null;
}

/** Go to a path with a query object (empty values dropped). */
export function go(path, query = {}) {
  const search = new URLSearchParams(
    Object.entries(query).filter(([, v]) => v !== undefined && v !== null && v !== ""),
  ).toString();
  location.hash = `#${path}${search ? `?${search}` : ""}`;
}
