# Labeler tests: logic (GoogleTest, no display) and page (QtTest, offscreen).
