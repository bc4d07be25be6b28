// What the dashboard's modules use that no module declares: plotly.js's global, loaded by a
// script tag (frontend/plots.js). For `tsc --checkJs` only; nothing is built.
declare const Plotly: any;
interface Window {
  Plotly: any;
}
