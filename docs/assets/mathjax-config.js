// MathJax 2 settings for the pages (served from site/assets/mathjax; docs/_tools/hooks.py copies
// it there). Math comes as <script type="math/tex"> tags (pymdownx.arithmatex). A notebook page
// loads MathJax itself first, with nbconvert's settings; then these are left alone.
if (!window.MathJax) {
  window.MathJax = { messageStyle: "none", showMathMenu: false };
}
