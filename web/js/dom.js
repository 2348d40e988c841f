// DOM elements in one call, for the panels that build their markup in code.

// el('button', { class: 'b', onclick: f, title: 't' }, 'text', child). `class` sets the class
// name, `on…` adds a listener, anything else is an attribute; the rest are children.
export const el = (tag, attrs = {}, ...kids) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const c of kids) e.append(c);
  return e;
};

// The same with properties: elProps('option', { value: 'a', textContent: 'A', dataset: { k: 'v' } }).
// `class` sets the class name, `dataset` is merged into the element's, a key the element has as a
// property (textContent, htmlFor, onclick, …) sets the property, anything else is an attribute.
// (So `hidden: ''` here means NOT hidden, unlike el().) Used by the disturbance panel and the
// Paper view (with its Monte Carlo panel).
export const elProps = (tag, props = {}, ...children) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(props)) {
    if (k === 'class') e.className = v;
    else if (k === 'dataset') Object.assign(e.dataset, v);
    else if (k in e) e[k] = v;
    else e.setAttribute(k, v);
  }
  e.append(...children);
  return e;
};
