// The banner across the top when the bench link (or the service) is lost: one line per reason.

const problems = new Map();

function show() {
  const banner = document.getElementById("banner");
  banner.replaceChildren(
    ...[...problems.values()].map((text) => {
      const line = document.createElement("div");
      line.textContent = text;
      return line;
    }),
  );
  banner.hidden = problems.size === 0;
}

/** Raise (text) or clear (null) one reason for the banner. */
export function problem(key, text) {
  if (text) problems.set(key, text);
  else problems.delete(key);
  show();
}

export function clearProblems() {
  problems.clear();
  show();
}
