// A DOM element in one call, for the panels that build their markup in code:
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
