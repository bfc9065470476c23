// The browser side of qwidget.widget.reach: keyboard on the grid, a live region, names for
// the stock controls' inputs, and the width the widget gets. Plain ES module (anywidget).
//
// The view sits inside the QLearningWidget's root (.qw-root); it finds the grid canvas
// (.qw-canvas) and the controls there, also when they render after it (MutationObserver).

const KEYS = {
  " ": "step",
  r: "run",
  R: "run",
  Enter: "apply",
  ArrowUp: "UP",
  ArrowDown: "DOWN",
  ArrowLeft: "LEFT",
  ArrowRight: "RIGHT",
};
// Elements a person operates; a stock control's label is not tied to them.
const INPUTS = "input, select, textarea, button, [role='slider']";

function render({ model, el }) {
  el.classList.add("qw-reach");
  const live = document.createElement("div");
  live.className = "qw-live";
  live.setAttribute("role", "status");
  live.setAttribute("aria-live", "polite");
  live.setAttribute("aria-atomic", "true");
  el.appendChild(live);
  const speak = () => {
    live.textContent = model.get("announcement");
  };
  model.on("change:announcement", speak);
  speak();

  let root = null;
  let grid = null;

  const nameControls = () => {
    // Stock dropdowns and text boxes with a description drop their tooltip, and a label
    // without one says "null" on hover: give each control its tooltip on its own element.
    for (const [css, tip] of Object.entries(model.get("tips") || {})) {
      for (const control of root.querySelectorAll(`.${css}`)) {
        if (control.getAttribute("title") !== tip) control.setAttribute("title", tip);
      }
    }
    for (const label of root.querySelectorAll("[title='null']")) label.removeAttribute("title");
    const names = model.get("names") || {};
    for (const [css, name] of Object.entries(names)) {
      for (const control of root.querySelectorAll(`.${css}`)) {
        for (const input of control.querySelectorAll(INPUTS)) {
          if (input.getAttribute("aria-label") !== name) input.setAttribute("aria-label", name);
        }
      }
    }
  };

  const labelGrid = () => {
    if (grid && grid.getAttribute("aria-label") !== model.get("grid_label")) {
      grid.setAttribute("aria-label", model.get("grid_label"));
    }
  };

  const adopt = (candidate) => {
    grid = candidate;
    grid.tabIndex = 0;
    grid.setAttribute("role", "application");
    grid.setAttribute("aria-roledescription", "grid world");
    labelGrid();
    // A click on the canvas gives it the keyboard (ipycanvas may keep the default focus).
    grid.addEventListener("pointerdown", () => grid.focus({ preventScroll: true }));
    grid.addEventListener("blur", () => model.send({ key: "blur" }));
  };

  const setUp = () => {
    root = el.closest(".qw-root");
    if (!root) return false;
    const candidate = root.querySelector(".qw-canvas");
    if (candidate && candidate !== grid) adopt(candidate);
    nameControls();
    return true;
  };

  // Keys are caught on the way down (window, capture phase), before JupyterLab's or
  // Notebook 7's shortcut handlers on the document, whichever phase they listen in.
  const onKey = (event) => {
    if (!grid || !(event.target === grid || grid.contains(event.target))) return;
    if (event.ctrlKey || event.metaKey || event.altKey) return;
    if (event.key === "Enter" && event.shiftKey) return; // Shift+Enter still runs the cell
    const key = KEYS[event.key];
    if (!key) return;
    event.preventDefault();
    event.stopPropagation();
    event.stopImmediatePropagation();
    if (event.repeat && (key === "run" || key === "apply")) return; // a held key toggles once
    model.send({ key });
  };
  window.addEventListener("keydown", onKey, true);
  // Swallow the matching keyup/keypress too: nothing else should act on half a key.
  const onOther = (event) => {
    if (grid && event.target === grid && KEYS[event.key] && !event.ctrlKey && !event.metaKey) {
      event.stopPropagation();
    }
  };
  window.addEventListener("keyup", onOther, true);
  window.addEventListener("keypress", onOther, true);

  // Panels rewrite their HTML every frame: look again once per frame at most.
  let pending = false;
  const observer = new MutationObserver(() => {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => {
      pending = false;
      setUp();
    });
  });
  let sizes = null;
  const watch = () => {
    if (!setUp()) {
      requestAnimationFrame(watch); // not in the page yet
      return;
    }
    observer.observe(root, { childList: true, subtree: true });
    // The width the widget gets: the output area it sits in, not the widget itself.
    const area = root.parentElement || root;
    sizes = new ResizeObserver(measure);
    sizes.observe(area);
    window.addEventListener("resize", measure);
  };
  // The room the widget has: its output area's width and the window's height.
  const measure = () => {
    const area = root && (root.parentElement || root);
    if (!area) return;
    const width = Math.round(area.getBoundingClientRect().width);
    const height = Math.round(window.innerHeight);
    if (width > 0 && (width !== model.get("width") || height !== model.get("height"))) {
      model.set("width", width);
      model.set("height", height);
      model.save_changes();
    }
  };
  watch();
  model.on("change:grid_label", labelGrid);
  model.on("change:names change:tips", () => root && nameControls());

  return () => {
    window.removeEventListener("keydown", onKey, true);
    window.removeEventListener("keyup", onOther, true);
    window.removeEventListener("keypress", onOther, true);
    observer.disconnect();
    if (sizes) sizes.disconnect();
    window.removeEventListener("resize", measure);
  };
}

export default { render };
