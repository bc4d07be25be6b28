// plotly.js, loaded only by the pages that plot (it is 4.8 MB: the console's first load skips it).

let loading = null;

/** Resolves once the global Plotly (served from the plotly package at /static) is there. */
export function loadPlotly() {
  if (!loading) {
    loading = new Promise((resolve, reject) => {
      const script = document.createElement("script");
      script.src = "/static/plotly.min.js";
      script.onload = () => resolve(window.Plotly);
      script.onerror = () => {
        loading = null;
        reject(new Error("plotly.js did not load"));
      };
      document.head.append(script);
    });
  }
  return loading;
}

export const CONFIG = {
  displaylogo: false,
  responsive: true,
  modeBarButtonsToRemove: ["lasso2d", "select2d"],
};

/**
 * A compact layout: title, legend under it, linear axes (typed: plotly need not guess).
 * @param {string} title
 * @param {string} yTitle
 * @param {{xaxis?: object, yaxis?: object, [key: string]: unknown}} [options]
 */
export function layout(title, yTitle, { xaxis = {}, yaxis = {}, ...extra } = {}) {
  return {
    title: { text: title, font: { size: 13 }, x: 0.01, xanchor: "left", y: 0.98, yanchor: "top" },
    margin: { l: 60, r: 16, t: 46, b: 36 },
    xaxis: { type: "linear", title: { text: "t / s" }, ...xaxis },
    yaxis: { type: "linear", title: { text: yTitle }, ...yaxis },
    legend: {
      orientation: "h",
      x: 1,
      xanchor: "right",
      y: 1.0,
      yanchor: "bottom",
      font: { size: 11 },
    },
    ...extra,
  };
}

/** A line trace. */
export function line(name, x, y, dash = "solid") {
  return { type: "scatter", mode: "lines", name, x, y, line: { width: 1.5, dash } };
}
