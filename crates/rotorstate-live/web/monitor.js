placeholder (h-page replaces this file)
