// The login page: POST /auth/login sets the session cookie (HttpOnly); the page keeps nothing.

import { api } from "./api.js";
import { h, replace } from "./dom.js";

export function loginView(root, onLoggedIn) {
  const message = h("p", { class: "form-message", role: "alert" });
  const form = h(
    "form",
    { class: "card login", "aria-label": "Log in" },
    h("h1", null, "TrackBench"),
    h("p", { class: "muted" }, "Brake test bench for tracked vehicles. Log in to continue."),
    h("label", { for: "username" }, "User name"),
    h("input", { id: "username", name: "username", autocomplete: "username", required: true }),
    h("label", { for: "password" }, "Password"),
    h("input", {
      id: "password",
      name: "password",
      type: "password",
      autocomplete: "current-password",
      required: true,
    }),
    h("button", { type: "submit", class: "primary" }, "Log in"),
    message,
  );
  form.addEventListener("submit", async (event) => {
    event.preventDefault();
    message.textContent = "";
    try {
      await api("/auth/login", {
        method: "POST",
        body: { username: form.username.value, password: form.password.value },
      });
      onLoggedIn();
    } catch (error) {
      message.textContent = error.message;
      form.password.select();
    }
  });
  replace(root, form);
  form.username.focus();
}
